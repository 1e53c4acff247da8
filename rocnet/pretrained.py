"""The pretrained model shipped inside the package (``rocnet/weights/``, docs/model-card.md).

path = pretrained_path()          # the checkpoint, through importlib.resources
model = load_pretrained()         # a RoCNet in eval mode, loaded once per process
"""

from __future__ import annotations

import functools
import sys
from importlib import resources
from pathlib import Path

from rocnet.model import RoCNet

WEIGHTS = "rocnet-small.pt"
NOTICE = (
    "rocnet: no model given, using the shipped pretrained weights "
    "(rocnet/weights/{name}, docs/model-card.md)"
)


def pretrained_path() -> Path:
    path = Path(str(resources.files("rocnet.weights") / WEIGHTS))
    if not path.is_file():
        raise ValueError(
            f"the shipped weights {WEIGHTS} are missing from {path.parent}; "
            "reinstall rocnet or pass a model"
        )
    return path


@functools.cache
def load_pretrained() -> RoCNet:
    """The shipped model; says so once on standard error."""
    print(NOTICE.format(name=WEIGHTS), file=sys.stderr)
    return RoCNet.from_checkpoint(pretrained_path())
