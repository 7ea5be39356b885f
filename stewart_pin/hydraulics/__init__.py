"""Hydraulic layer: cylinder and friction, valve, the pressure/command solve, power pack."""
