"""Control: the controller laws, the registry (the one list of kinds) and controller design.
Imports the machine and the SDOF closed forms, nothing above."""
