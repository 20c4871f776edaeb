"""The ``planhrc`` command line."""
