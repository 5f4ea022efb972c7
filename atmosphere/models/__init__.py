"""The sky models: one module per model, each written against ``skyref.atmosphere`` only.

``base`` holds the protocols every model follows (``SkyModel``, ``AerialModel``, ``SunModel``,
``CaseLike``), ``NotCovered`` and the spectral helpers; ``common`` the helpers several models
share. Models are found by name through ``skyref.validate.registry``.
"""
