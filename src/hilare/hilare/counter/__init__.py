"""The demonstration module ``counter``: every framework feature on a trivial payload."""
