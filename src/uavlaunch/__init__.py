"""uavlaunch: a simulator for pneumatic UAV launchers."""

__version__ = "0.1.0"
