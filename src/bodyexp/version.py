"""The package version: part of every stored run's identity (runs of another version
are not mixed into a database)."""

__version__ = "0.3.0"
