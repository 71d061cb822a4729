"""scenesit: scene-aware living-space simulation.

From a reconstructed room (scan or mesh) to a MuJoCo scene with its seats, simulated
humans who walk there and sit down, and a rendered video. Stages, in data-flow order:
``synth`` (test rooms), ``reconstruct``, ``affordance``, ``sim``, ``motion``, ``control``,
``render``; ``pipeline`` chains them and ``cli`` is the command line.
"""
__version__ = "0.1.0"
__all__ = ["__version__"]
