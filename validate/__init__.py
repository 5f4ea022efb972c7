"""The skyref.validate package."""
