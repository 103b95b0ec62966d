"""The ``kinskel`` command: a thin layer over :mod:`kinskel_usd.api`."""
