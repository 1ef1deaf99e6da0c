"""The thesis's own studies, one module each: chapters 1 and 3–5 and the noise study of the adaptive law."""
