"""One run per output folder: a command owns the folder it writes, never mixes two runs in it, never
destroys a complete earlier run before the new one is complete, and marks a run that did not finish.

The folder carries a manifest, ``.docvo-run.json`` (the command, ``"status"``: ``"incomplete"``
while the run works, then ``"complete"``; ``"interrupted"`` or ``"failed"`` if it stopped).  Given
``OUT``, :func:`owned_output` decides where the run writes:

* ``OUT`` missing or empty: into ``OUT`` itself;
* ``OUT`` holds a run that did not complete (its manifest says so): that partial run is deleted
  (nothing complete is lost) and the new one writes into ``OUT``;
* ``OUT`` holds a complete run (a manifest saying so, or, for folders written before manifests, the
  command's signature file such as ``metrics.json``, deprecated and recognised until docvo 0.2.0,
  with a :class:`DeprecationWarning`): into the sibling ``OUT.new``, which replaces
  ``OUT`` only once the run is complete (``OUT`` -> ``OUT.old``, ``OUT.new`` -> ``OUT``, ``OUT.old``
  deleted); a run stopped before that leaves ``OUT`` as it was and its partial output in ``OUT.new``;
* ``OUT`` holds anything else (files no docvo command wrote): refused, nothing is touched.

A rerun with fewer methods, frames or channels therefore leaves none of the earlier run's files
beside the new ones.  Files are still written atomically inside the folder (:mod:`docvo.data.atomic`).

A command may name flat sub-folders to ``keep``: results that stay valid from run to run, such as a
campaign's store of finished cells (each file checked by its own digest when it is read).  Their
files are carried into every rerun: hard-linked into ``OUT.new`` (copied where the file system
cannot link; the stores replace a file by renaming a new one over it, so the earlier run's copy is
never written through the link), kept when a partial run is cleared, and moved back into ``OUT``
from a rerun that stopped.  Stopping a campaign therefore never loses a finished cell.
"""

from __future__ import annotations

import json
import os
import shutil
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from docvo.data.atomic import prepare_output_dir, write_json_atomic

MANIFEST = ".docvo-run.json"


class OutputFolderError(ValueError):
    """The output folder holds files that no docvo run wrote; the message names it."""


def _manifest(folder: Path) -> dict | None:
    try:
        doc = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def _mark(folder: Path, command: str, status: str) -> None:
    # no time or process id: two identical runs must write identical folders
    write_json_atomic(folder / MANIFEST, {"command": command, "status": status})


def _is_ours(folder: Path, signature: tuple[str, ...]) -> bool:
    if _manifest(folder) is not None:
        return True
    found = next((name for name in signature if (folder / name).exists()), None)
    if found is not None:  # a folder from before manifests (384ef98): recognised until 0.2.0
        warnings.warn(f"{folder} has no {MANIFEST} (it was written before docvo's run manifests): recognising it by "
                      f"its {found} is deprecated and will be removed in docvo 0.2.0, after which such a folder is "
                      "refused like any folder docvo did not write; rerun once to give it a manifest",
                      DeprecationWarning, stacklevel=4)
    return found is not None


def _files(folder: Path) -> list[Path]:
    return sorted(f for f in folder.iterdir() if f.is_file()) if folder.is_dir() else []


def _carry(source: Path, target: Path, link: bool) -> None:
    """The files of flat folder ``source`` into ``target`` (created): hard links (copies where the
    file system refuses) when ``link``, else moved over what ``target`` holds under the same name."""
    target.mkdir(parents=True, exist_ok=True)
    for f in _files(source):
        if not link:
            os.replace(f, target / f.name)
            continue
        try:
            os.link(f, target / f.name)
        except OSError:
            shutil.copy2(f, target / f.name)


def _recover_swap(out: Path, new: Path, old: Path, keep: tuple[str, ...]) -> None:
    """Finish or undo a swap that a killed process left half done."""
    if old.exists():
        if out.exists():
            shutil.rmtree(old)   # the swap was done; only the deletion was not
        else:
            old.rename(out)      # killed between the two renames: the earlier run goes back
    if new.exists():
        if not _is_ours(new, ()):
            raise OutputFolderError(f"{new} exists and was not written by docvo; move it away (docvo writes a rerun there)")
        if not out.exists():
            new.rename(out)      # the earlier run is gone: the rerun's folder is all there is
            return
        for name in keep:        # what the stopped rerun finished stays valid
            _carry(new / name, out / name, link=False)
        shutil.rmtree(new)       # a rerun that never completed


def _clear(folder: Path, keep: tuple[str, ...]) -> None:
    """Delete everything in ``folder`` but the entries named in ``keep``."""
    for entry in folder.iterdir():
        if entry.name in keep:
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()


@contextmanager
def owned_output(directory: str | os.PathLike[str], command: str, signature: tuple[str, ...] = (),
                 keep: tuple[str, ...] = ()) -> Iterator[Path]:
    """The folder a ``command`` run writes into (see the module docstring); on a clean exit the run
    is marked complete and, where it was written beside a complete earlier run, swapped in.
    ``signature``: files that mark a folder as this command's output from before manifests (deprecated:
    recognised until docvo 0.2.0, with a :class:`DeprecationWarning`);
    ``keep``: flat sub-folders whose files every rerun starts with."""
    out = Path(os.path.abspath(directory))  # "." and "x/.." have no name to put ".new" after
    new, old = out.with_name(out.name + ".new"), out.with_name(out.name + ".old")
    _recover_swap(out, new, old, keep)
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"{out} is a file, not an output folder")
    target = out
    if out.is_dir() and any(out.iterdir()):
        manifest = _manifest(out)
        if manifest is not None and manifest.get("status") != "complete":
            _clear(out, keep)    # an earlier run that did not finish: nothing complete to keep
        elif _is_ours(out, signature):
            target = new
        else:
            raise OutputFolderError(f"{out} is not empty and holds no docvo output; choose a new or empty folder "
                                    f"(a {command} owns its output folder and replaces what is in it)")
    prepare_output_dir(target)
    if target == new:
        for name in keep:
            _carry(out / name, new / name, link=True)
    _mark(target, command, "incomplete")
    try:
        yield target
    except BaseException as e:
        _mark(target, command, "interrupted" if isinstance(e, KeyboardInterrupt) else "failed")
        if target == new:
            e.add_note(f"{out} is unchanged; the partial new run is in {new}")
        raise
    _mark(target, command, "complete")
    if target == new:
        out.rename(old)
        new.rename(out)
        shutil.rmtree(old)
