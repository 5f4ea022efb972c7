"""The skyref.scenes package."""
