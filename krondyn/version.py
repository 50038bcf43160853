"""krondyn's version number, in a module of its own so that every stage can read it
without importing the package root (and so without reaching above itself)."""

__all__ = ["__version__"]

__version__ = "0.1.0"
