"""Inputs: scenario and program files parsed, checked and resolved once (a frozen Scenario).
Imports the machine and control layers, never the simulator or a study."""
