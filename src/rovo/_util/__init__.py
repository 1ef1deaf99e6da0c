"""Helpers every layer of rovo uses and none of them is about: atomic outputs, strict JSON, progress, signals, tables, checks.

The bottom layer: its modules import nothing else of rovo.
"""
