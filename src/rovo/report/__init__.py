"""The run folder's report: one document structure (:mod:`.document`) rendered as HTML and as Markdown."""
