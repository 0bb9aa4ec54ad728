"""The package version, in one place: the package root, the studies and the build read it here."""

__version__ = "0.1.0"
