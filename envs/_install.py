"""The install check: an installed copy refuses to share its package folders with another.

The wheel installs the top-level packages ``envs`` and ``agents``, names that other
distributions use too (``openai-agents`` imports as ``agents``). pip puts both distributions'
files into the same folder without a warning, the later install overwriting the earlier's
files, and no packaging metadata lets a wheel declare the clash. So ``import envs`` (and with
it ``import agents``) of a non-editable install raises ImportError when the ``envs/`` or
``agents/`` folder beside its ``minjerk_bench-*.dist-info`` holds an entry that the RECORD
there does not list, or an ``__init__.py`` of another size than recorded; the message names
the distributions whose RECORD or ``top_level.txt`` claims the same package and the fix. A
checkout or an editable install has no dist-info beside its packages and is not checked.
Only a foreign package whose every file has the name of one of ours goes unnoticed.
"""

import os

PACKAGES = ("envs", "agents")


def _record(site: str, dist_info: str) -> bytes | None:
    """``dist_info``'s RECORD between newlines, or None without one."""
    try:
        with open(os.path.join(site, dist_info, "RECORD"), "rb") as record:
            return b"\n" + record.read() + b"\n"
    except OSError:
        return None


def _owners(site: str, names: list[str], skip: str, packages: set[str]) -> list[str]:
    """``name version`` of the distributions in ``site`` (but ``skip``) claiming a package."""
    owners = []
    for name in sorted(names):
        if name == skip or not name.endswith((".dist-info", ".egg-info")):
            continue
        for listing in ("RECORD", "top_level.txt"):
            try:
                with open(os.path.join(site, name, listing), encoding="utf-8") as file:
                    claimed = {line.split(",", 1)[0].split("/", 1)[0].strip() for line in file}
            except OSError:
                continue
            if claimed & packages:
                owners.append(name.rsplit(".", 1)[0].replace("-", " ", 1))
                break
    return owners


def install_clash(site: str) -> str | None:
    """Why the minjerk-bench install in folder ``site`` shares a package folder, or None."""
    try:
        names = os.listdir(site)
    except OSError:
        return None
    ours = next(
        (n for n in names if n.startswith("minjerk_bench-") and n.endswith(".dist-info")), None
    )
    record = _record(site, ours) if ours else None
    if not record:
        return None
    files = dict(line.partition(b",")[::2] for line in record.split(b"\n"))
    foreign = []
    for package in PACKAGES:
        try:
            entries = list(os.scandir(os.path.join(site, package)))
        except OSError:
            continue
        for entry in entries:
            if entry.name == "__pycache__":
                continue
            path = f"{package}/{entry.name}"
            key = os.fsencode(path)
            if entry.is_dir():
                if b"\n" + key + b"/" not in record:
                    foreign.append(path + "/")
            elif key not in files:
                foreign.append(path)
            elif entry.name == "__init__.py":
                size = files[key].rpartition(b",")[2].strip()
                if size != str(entry.stat().st_size).encode():
                    foreign.append(path + " (not the recorded file)")
    if not foreign:
        return None
    packages = {path.split("/", 1)[0] for path in foreign}
    owners = _owners(site, names, ours, packages)
    shown = ", ".join(foreign[:4]) + (", ..." if len(foreign) > 4 else "")
    others = " and ".join(owners) if owners else "files that no installed distribution lists"
    version = ours[len("minjerk_bench-") : -len(".dist-info")]
    uninstall = " ".join(["minjerk-bench", *(owner.split(" ", 1)[0] for owner in owners)])
    return (
        f"the installed minjerk-bench {version} shares its package folder(s) "
        f"{' and '.join(sorted(packages))} in {site} with {others} ({shown}): pip installs "
        "both distributions into one folder, and the later install overwrote the other's "
        "files. Install minjerk-bench in a virtual environment of its own, or run "
        f"`pip uninstall {uninstall}` and reinstall the one you need."
    )


def check_install() -> None:
    """Raise ImportError if this installed copy shares a package folder (see the module)."""
    message = install_clash(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    if message:
        raise ImportError(message)
