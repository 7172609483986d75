"""The one exception type users see: a clear, one-line message naming the offending value."""


class TaperarmError(ValueError):
    """Bad input or an impossible request.  The CLI prints ``taperarm: <message>`` and exits 2."""
