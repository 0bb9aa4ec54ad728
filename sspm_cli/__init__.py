"""sspm: modal-space decoupled design of symmetric spatial parallel mechanisms."""

__version__ = "0.1.0"
