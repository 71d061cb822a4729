"""scenesit: scene-aware living-space simulation.

From a reconstructed room (scan or mesh) to a MuJoCo scene with its seats, simulated
humans who walk there and sit down, and a rendered video. Stages, in data-flow order:
``synth`` (test rooms), ``reconstruct``, ``affordance``, ``sim``, ``motion``, ``control``,
``render``; ``populate`` fills a room with people; ``pipeline`` chains them and ``cli`` is
the command line. ``scenesit.populate_room(...)`` is ``pipeline.populate_room`` (imported on use).
"""
__version__ = "0.1.0"
__all__ = ["__version__", "populate_room"]


def __getattr__(name: str):
    if name == "populate_room":  # lazy: `import scenesit` stays light
        from scenesit.pipeline import populate_room
        return populate_room
    raise AttributeError(f"module 'scenesit' has no attribute {name!r}")
