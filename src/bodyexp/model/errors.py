"""The error a bad setting raises, apart from the settings so that every module of the
model can raise it without importing them."""


class SettingsError(ValueError):
    """A setting is unknown or has a bad value; the message names it."""
