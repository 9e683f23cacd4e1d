"""Controllers for brachiation robots: the interface and the NMPC of the paper."""

from .controller import Controller, ZeroTorque

__all__ = ["Controller", "ZeroTorque"]
