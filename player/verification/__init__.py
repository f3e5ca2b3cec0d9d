"""Verification of the trajectory library in physics (``python -m player verify``), the
choice of a transition's heading per tray, and the gate that lets only verified entries
play in missions."""
