"""The Python quick start (docs/usage.md, linked from the README) runs as printed, through the public
API of ``docvo/__init__.py``, and the correction it shows reduces the pose error."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "docs" / "usage.md"


def test_quick_start_runs_and_the_correction_reduces_the_error(one_torch_thread) -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    assert blocks, "docs/usage.md has no python block"
    namespace: dict = {}
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(blocks[0], str(README), "exec"), namespace)
    relative_pose_error = namespace["relative_pose_error"]
    rot0, trans0 = relative_pose_error(namespace["T_init"].float()[None], namespace["T_gt"].float())
    rot1, trans1 = relative_pose_error(namespace["result"].T, namespace["T_gt"].float())
    assert float(rot1) < float(rot0) and float(trans1) < float(trans0)


def test_the_public_api_resolves_every_name() -> None:
    """Every name ``docvo.__all__`` lists is importable from its module (the lazy table has no typo)."""
    import docvo

    for name in docvo.__all__:
        assert getattr(docvo, name) is not None, name
