"""washsim3d: 3D multibody study tool for the vibration and walk of front-loading washers."""

__version__ = "0.1.0"
