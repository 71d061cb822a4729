"""``python -m scenesit.motion``: regenerate the shipped clips (``scenesit/motion/clips/*.npz``)."""
from scenesit.motion.library import regenerate_clips

for _path in regenerate_clips():
    print(_path)
