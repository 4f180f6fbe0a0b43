"""The one exception the metrics package raises for input it refuses."""


class MetricInputError(ValueError):
    """Input a metric refuses: wrong shape, non-finite pixels, empty mask, ...

    Every message states the rule that was broken and echoes the offending
    value, so a report or CLI can print it as one line without a traceback.
    Subclassing :class:`ValueError` keeps ``except ValueError`` callers working.
    """
