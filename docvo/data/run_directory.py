"""One run per output folder, and docvo deletes only what it wrote.

A command owns the folder it writes, never mixes two runs in it, never destroys a complete earlier
run before the new one is complete, marks a run that did not finish, and never deletes, moves or
replaces a file it did not write itself.

The proof is the folder's manifest, ``.docvo-run.json``: the command kind (``"command"``: ``run``,
``render``, ``study``, ...), ``"status"`` (``"incomplete"`` while the run works, then ``"complete"``;
``"interrupted"`` or ``"failed"`` if it stopped), the sub-folders it keeps (``"keep"``) and
``"files"``, the sorted relative paths it wrote (a folder it created and left empty ends in ``/``),
written atomically and with no time or process id, so two identical runs write identical folders.
While the run works, each path is also appended to ``.docvo-run.journal`` *before* the file
appears, so a run killed with SIGKILL still names everything it wrote; the journal is removed when
the run stops.  What the run wrote is seen by a Python audit hook (:func:`sys.addaudithook`) on
the file system calls of this process that create a file or folder inside it (``open`` for writing,
``os.rename``/``os.replace``, ``os.link``, ``os.mkdir``): every writer (docvo's atomic files, sim's
frames, numpy, torch) is covered without taking part.

Given ``OUT``, :func:`owned_output` decides where the run writes:

* ``OUT`` missing or empty: into ``OUT`` itself;
* ``OUT`` holds a run of this command that did not complete: the files its manifest (and journal)
  lists are deleted (nothing complete is lost) and the new run writes into ``OUT``;
* ``OUT`` holds a complete run of this command: into the sibling ``OUT.new``, which replaces ``OUT``
  only once the run is complete (``OUT`` -> ``OUT.old``, ``OUT.new`` -> ``OUT``, the files listed in
  ``OUT.old``'s manifest deleted); a run stopped before that leaves ``OUT`` as it was and its partial
  output in ``OUT.new``;
* anything else is refused before anything is touched, with the reason and the fix: a folder with no
  manifest (a user's folder, a dataset, or a docvo folder from before manifests listed their files),
  a run of another command (a render given to ``run --out``), or a run whose folder holds a file or
  folder its manifest does not list (the first one is named).

``OUT.old`` and ``OUT.new`` are docvo's only when their own manifest says so (a complete run of this
command for ``OUT.old``, a run of this command for ``OUT.new``); a user's ``res.old/`` is refused,
never renamed or removed.  A run that adds a run of its own to a complete one (``docvo demo``'s
network rows in ``OUT/networks``, :func:`sub_run`) names it in the parent's manifest (``"runs"``:
folder -> command) first; such a sub-folder is judged and deleted by its own manifest, any other
one (a render put into a run's folder) is foreign.  Hidden temporaries of :mod:`docvo.data.atomic`
(``.NAME.XXXXXXXX.tmp``) are docvo's.  :func:`check_apart` refuses an output folder that is, lies
inside, or contains one of the command's inputs.

A command may name sub-folders to ``keep``: results that stay valid from run to run, such as a
campaign's store of finished cells (each file checked by its own digest when it is read).  A kept
folder is carried whole, every file and sub-folder whoever wrote it, and never deleted: hard-linked
into ``OUT.new`` (copied where the file system cannot link; the stores replace a file by renaming a
new one over it, so the earlier run's copy is never written through the link), kept in place when a
partial run is cleared, moved back into ``OUT`` from a rerun that stopped, and what ``OUT.old`` holds
that the new run does not is moved into ``OUT`` at the swap.  Stopping a campaign therefore never
loses a finished cell, and a user's file in ``cells/`` stays where it is.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, Iterable, Iterator, Mapping

from docvo.data.atomic import TEMPORARY_NAME, prepare_output_dir, write_json_atomic

MANIFEST = ".docvo-run.json"
JOURNAL = ".docvo-run.journal"



_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_TRUNC


class OutputFolderError(ValueError):
    """The output folder holds files that docvo did not write, or belongs to another command, or
    overlaps an input; the message names the file or folders and the fix."""


def _manifest(folder: Path) -> dict[str, Any] | None:
    try:
        doc = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and isinstance(doc.get("command"), str) else None


def _listed(folder: Path, manifest: dict[str, Any]) -> set[str]:
    """What the run in ``folder`` says it wrote: its manifest's files and, if it was killed, its journal's."""
    files = manifest.get("files")
    listed = {f for f in files if isinstance(f, str)} if isinstance(files, list) else set()
    try:
        listed |= set((folder / JOURNAL).read_text().splitlines())
    except OSError:
        pass
    return listed


def _parents(listed: set[str]) -> set[str]:
    """Every folder (``a/``, ``a/b/``) above a listed path, and the listed folders themselves."""
    out = {f for f in listed if f.endswith("/")}
    for f in listed:
        parts = f.rstrip("/").split("/")[:-1]
        out.update("/".join(parts[: i + 1]) + "/" for i in range(len(parts)))
    return out


def _sub_runs(manifest: dict[str, Any]) -> dict[str, str]:
    """The sub-runs a manifest names (folder name -> command), with the ``.new``/``.old`` siblings they make."""
    runs = manifest.get("runs")
    named = {k: v for k, v in runs.items() if isinstance(k, str) and isinstance(v, str)} if isinstance(runs, dict) else {}
    return {f"{name}{suffix}": command for name, command in named.items() for suffix in ("", ".new", ".old")}


def _walk(folder: Path, manifest: dict[str, Any], listed: set[str], keep: tuple[str, ...],
          prefix: str = "") -> Iterator[tuple[Path, bool]]:
    """``(entry, ours)`` for each entry of ``folder`` (sorted, depth first, a folder after what it
    holds): ``ours`` when the manifest lists it, it is a temporary of an atomic write, or it lies in a
    sub-folder docvo wrote; a sub-run the manifest names (:func:`sub_run`) is judged by its own
    manifest.  Kept sub-folders and the manifest and journal themselves are not visited."""
    parents, runs = _parents(listed), _sub_runs(manifest) if not prefix else {}
    for entry in sorted(folder.iterdir()):
        rel = prefix + entry.name
        if not prefix and entry.name in (MANIFEST, JOURNAL, *keep):
            continue
        if entry.is_dir() and not entry.is_symlink():
            if rel + "/" in parents:
                yield from _walk(entry, manifest, listed, keep, rel + "/")
                yield entry, True
                continue
            nested = _manifest(entry) if rel in runs else None
            if nested is not None and nested["command"] == runs[rel]:
                yield from _walk(entry, nested, _listed(entry, nested), tuple(nested.get("keep") or ()))
                yield entry, True
                continue
            yield entry, False
        else:
            yield entry, rel in listed or bool(TEMPORARY_NAME.fullmatch(entry.name))


def _first_foreign(folder: Path, manifest: dict[str, Any], keep: tuple[str, ...]) -> Path | None:
    return next((entry for entry, ours in _walk(folder, manifest, _listed(folder, manifest), keep) if not ours), None)


def _delete_listed(folder: Path, manifest: dict[str, Any], keep: tuple[str, ...]) -> None:
    """Delete what ``_walk`` calls ours (files, then the folders they leave empty); the rest stays."""
    for entry, ours in list(_walk(folder, manifest, _listed(folder, manifest), keep)):
        if not ours:
            continue
        if entry.is_dir() and not entry.is_symlink():
            for name in (MANIFEST, JOURNAL):  # a nested run's own records, once its files are gone
                if (entry / name).exists() and all(p.name in (MANIFEST, JOURNAL) for p in entry.iterdir()):
                    (entry / name).unlink()
            if not any(entry.iterdir()):
                entry.rmdir()
        else:
            entry.unlink(missing_ok=True)


def _remove_run(folder: Path, keep: tuple[str, ...]) -> None:
    """Delete the run in ``folder`` (kept folders already moved out): what its manifest lists, then
    the manifest and the folder once nothing else is left (anything else stays, and the next run
    names it)."""
    _delete_listed(folder, _manifest(folder) or {}, keep)
    if all(p.name in (MANIFEST, JOURNAL) for p in folder.iterdir()):
        shutil.rmtree(folder)


def _foreign_message(folder: Path, manifest: dict[str, Any] | None, command: str, signature: tuple[str, ...],
                     keep: tuple[str, ...]) -> str | None:
    """Why docvo may not replace the run in ``folder`` (None when it may)."""
    if manifest is None:
        old = next((name for name in signature if (folder / name).exists()), None)
        why = (f" (its {old} may be a docvo {command}'s from before run manifests: such folders are no longer replaced)"
               if old else "")
        return (f"{folder} is not empty and holds no docvo output (no {MANIFEST}){why}; choose a new or empty folder, or "
                f"move its files away (a {command} replaces only what an earlier {command} wrote)")
    if manifest["command"] != command:
        return (f"{folder} holds the output of docvo {manifest['command']}, not of docvo {command}; "
                f"a {command} does not replace it: choose another folder")
    foreign = _first_foreign(folder, manifest, keep)
    if foreign is None:
        return None
    older = "" if "files" in manifest else f" (its {MANIFEST} lists no files: it was written by an older docvo)"
    name = foreign.relative_to(folder)
    return (f"{folder} holds {name}, which docvo {command} did not write{older}; move {name} away or choose another "
            "folder (docvo deletes only what it wrote)")


def _link_or_copy(source: str, target: str) -> None:
    try:
        os.link(source, target)
    except OSError:
        shutil.copy2(source, target)


def _carry(source: Path, target: Path) -> None:
    """Kept folder ``source`` into ``target``, whole: every file hard-linked (copied where the file
    system refuses), sub-folders and symbolic links as they are."""
    if source.is_dir():
        shutil.copytree(source, target, symlinks=True, copy_function=_link_or_copy, dirs_exist_ok=True)


def _merge(source: Path, target: Path, replace: bool) -> None:
    """Move what kept folder ``source`` holds into ``target``; an entry ``target`` has already is moved
    over it when ``replace`` and dropped otherwise (then it is the same file, hard-linked, or one the
    store superseded).  Nothing else is ever dropped."""
    if not source.is_dir() or source.is_symlink():
        return
    target.mkdir(parents=True, exist_ok=True)
    for entry in sorted(source.iterdir()):
        there = target / entry.name
        if entry.is_dir() and not entry.is_symlink():
            _merge(entry, there, replace)
        elif not entry.is_symlink() and there.is_file() and not there.is_symlink() and os.path.samefile(entry, there):
            entry.unlink()        # two links of one file (rename would leave both)
        elif not os.path.lexists(there) or (replace and not there.is_dir()):
            os.replace(entry, there)
        elif not there.is_dir() or entry.is_symlink():
            entry.unlink()
    if not any(source.iterdir()):
        source.rmdir()


class _Recorder:
    """The paths this process creates inside ``root`` (see the module docstring), each appended to
    the journal before it appears.  Kept sub-folders are not recorded: they are carried whole."""

    def __init__(self, root: Path, keep: tuple[str, ...]) -> None:
        self.root = os.path.realpath(root) + os.sep
        self.keep = keep
        self.paths: set[str] = set()
        self.journal: IO[str] = open(root / JOURNAL, "w", encoding="utf-8")

    def add(self, path: str, folder: bool) -> None:
        if not path.startswith(self.root):
            return
        rel = path[len(self.root):].replace(os.sep, "/")
        top, name = rel.split("/", 1)[0], rel.rsplit("/", 1)[-1]
        if not rel or top in self.keep or rel in (MANIFEST, JOURNAL) or (not folder and TEMPORARY_NAME.fullmatch(name)):
            return
        rel += "/" if folder else ""
        if rel not in self.paths:
            self.paths.add(rel)
            self.journal.write(rel + "\n")
            self.journal.flush()  # in the kernel's hands before the file appears: a SIGKILL keeps it

    def written(self) -> list[str]:
        """What was recorded and is still there, sorted."""
        root = Path(self.root)
        return sorted(p for p in self.paths if ((root / p).is_dir() if p.endswith("/") else os.path.lexists(root / p)))

    def close(self) -> None:
        self.journal.close()
        Path(self.root, JOURNAL).unlink(missing_ok=True)


_RECORDERS: list[_Recorder] = []
_LOCK = threading.Lock()
_HOOKED = False


def _created_path(event: str, args: tuple[Any, ...]) -> tuple[Any, bool] | None:
    """The path an audited call creates (and whether it is a folder), or None."""
    if event in ("os.rename", "os.link"):
        return args[1], False
    if event == "os.mkdir":
        return args[0], True
    if event == "open":
        path, mode, flags = args
        writes = any(c in mode for c in "wxa+") if isinstance(mode, str) else bool(flags & _WRITE_FLAGS)
        return (path, False) if writes else None
    return None


def _audit(event: str, args: tuple[Any, ...]) -> None:
    if not _RECORDERS:
        return
    created = _created_path(event, args)
    if created is None or not isinstance(created[0], (str, bytes, os.PathLike)):
        return
    path = os.fsdecode(created[0])
    real = os.path.join(os.path.realpath(os.path.dirname(os.path.abspath(path))), os.path.basename(path))
    with _LOCK:
        for recorder in _RECORDERS:
            recorder.add(real, created[1])


@contextmanager
def _recording(root: Path, keep: tuple[str, ...]) -> Iterator[_Recorder]:
    global _HOOKED
    with _LOCK:
        if not _HOOKED:  # an audit hook cannot be removed: one for the process, idle without recorders
            sys.addaudithook(_audit)
            _HOOKED = True
    recorder = _Recorder(root, keep)
    with _LOCK:
        _RECORDERS.append(recorder)
    try:
        yield recorder
    finally:
        with _LOCK:
            _RECORDERS.remove(recorder)
        recorder.close()


def _mark(folder: Path, command: str, status: str, keep: tuple[str, ...], files: list[str],
          runs: Mapping[str, str] | None = None) -> None:
    # no time or process id: two identical runs must write identical folders
    write_json_atomic(folder / MANIFEST, {"command": command, "status": status, "keep": list(keep), "files": files,
                                          **({"runs": dict(sorted(runs.items()))} if runs else {})})


def _recover_swap(out: Path, new: Path, old: Path, command: str, keep: tuple[str, ...]) -> None:
    """Finish or undo a swap that a killed process left half done, and clear a stopped rerun; a
    sibling whose manifest does not make it this command's is refused, never touched."""
    if old.exists():
        manifest = _manifest(old)
        if manifest is None or manifest["command"] != command or manifest.get("status") != "complete":
            raise OutputFolderError(f"{old} exists and is not an earlier complete docvo {command} run (docvo moves one there "
                                    f"while a rerun replaces {out}); move {old} away or choose another folder")
        if out.exists():          # the swap was done; only the deletion was not
            for name in keep:
                _merge(old / name, out / name, replace=False)
            _remove_run(old, keep)
        else:
            old.rename(out)       # killed between the two renames: the earlier run goes back
    if new.exists():
        manifest = _manifest(new)
        if manifest is None or manifest["command"] != command:
            raise OutputFolderError(f"{new} exists and is not a docvo {command} rerun (docvo writes a rerun of {out} there); "
                                    f"move {new} away or choose another folder")
        if not out.exists():
            new.rename(out)       # the earlier run is gone: the rerun's folder is all there is
            return
        why = _foreign_message(new, manifest, command, (), keep)
        if why is not None:
            raise OutputFolderError(why)
        for name in keep:         # what the stopped rerun finished stays valid
            _merge(new / name, out / name, replace=True)
        _remove_run(new, keep)    # a rerun that never completed


def check_apart(out: str | os.PathLike[str], inputs: Iterable[tuple[str, str | os.PathLike[str] | None]]) -> None:
    """:class:`OutputFolderError` when output folder ``out`` is, lies inside or contains one of
    ``inputs`` (``(what names it, its path)``, e.g. ``("DATA", "seq")``, ``("--checkpoint", None)``: None is
    skipped), naming both paths: a run would write into its own input, or replace it with its output."""
    o = Path(os.path.realpath(out))
    for name, path in inputs:
        if path is None:
            continue
        i = Path(os.path.realpath(path))
        if o == i or i in o.parents or o in i.parents:
            where = "is" if o == i else "lies inside" if i in o.parents else "contains"
            raise OutputFolderError(f"the output folder {out} {where} the input {name} {path}; choose an output folder "
                                    "apart from the inputs")


@contextmanager
def owned_output(directory: str | os.PathLike[str], command: str, signature: tuple[str, ...] = (),
                 keep: tuple[str, ...] = ()) -> Iterator[Path]:
    """The folder a ``command`` run writes into (see the module docstring); on a clean exit the run
    is marked complete with the files it wrote and, where it was written beside a complete earlier
    run, swapped in.  ``signature``: the files of this command's output from before run manifests,
    named when such a folder is refused; ``keep``: sub-folders (top level) carried whole into every rerun."""
    out = Path(os.path.abspath(directory))  # "." and "x/.." have no name to put ".new" after
    new, old = out.with_name(out.name + ".new"), out.with_name(out.name + ".old")
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"{out} is a file, not an output folder; choose a folder")
    _recover_swap(out, new, old, command, keep)
    target = out
    if out.is_dir() and any(out.iterdir()):
        manifest = _manifest(out)
        why = _foreign_message(out, manifest, command, signature, keep)
        if why is not None:
            raise OutputFolderError(why)
        if manifest.get("status") == "complete":
            target = new
        else:                     # an earlier run that did not finish: nothing complete to keep
            _delete_listed(out, manifest, keep)
    prepare_output_dir(target)
    if target == new:
        for name in keep:
            _carry(out / name, new / name)
    _mark(target, command, "incomplete", keep, [])
    with _recording(target, keep) as recorder:
        try:
            yield target
        except BaseException as e:
            _mark(target, command, "interrupted" if isinstance(e, KeyboardInterrupt) else "failed", keep, recorder.written())
            if target == new:
                e.add_note(f"{out} is unchanged; the partial new run is in {new}")
            raise
        _mark(target, command, "complete", keep, recorder.written())
    if target == new:
        out.rename(old)
        new.rename(out)
        for name in keep:
            _merge(old / name, out / name, replace=False)
        _remove_run(old, keep)


@contextmanager
def sub_run(parent: str | os.PathLike[str], name: str, command: str) -> Iterator[Path]:
    """:func:`owned_output` of ``parent/name`` for a ``command`` run that belongs to the complete run in
    ``parent`` (``docvo demo``'s network rows in ``OUT/networks``): named in the parent's manifest
    (``"runs"``) before it starts, so that the parent's rerun replaces it, judged by its own manifest,
    while a folder put there by anyone else stays foreign to the parent."""
    folder = Path(os.path.abspath(parent))
    manifest = _manifest(folder)
    if manifest is None or manifest.get("status") != "complete":
        raise OutputFolderError(f"{folder} holds no complete docvo run to add a {command} run to")
    runs = {**manifest.get("runs", {}), name: command}
    _mark(folder, manifest["command"], "complete", tuple(manifest.get("keep") or ()), list(manifest.get("files") or []), runs)
    with owned_output(folder / name, command) as target:
        yield target
