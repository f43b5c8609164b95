"""Fetch the wheels that blender_manifest.toml lists into wheels/, checked against tools/wheels.lock.

    python tools/fetch_wheels.py            download what is missing or wrong, then check (idempotent)
    python tools/fetch_wheels.py --check    no network: exit 1 unless manifest, lock and wheels/ agree
    python tools/fetch_wheels.py --relock   after editing the manifest's list: fetch the new wheels
                                            and rewrite the lock with their sha256

The manifest's `wheels = [...]` is the one list of bundled wheels; the lock only adds a sha256
for each, so a wheel that changed on the index (or a truncated download) is caught before it
ships. Downloads go through pip, so the machine's pip configuration (index, proxy, certificates)
applies, and pip itself enforces the locked hash.

Standard library only: this runs before and outside Blender.
"""
import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MANIFEST = os.path.join(ROOT, "blender_manifest.toml")
LOCK = os.path.join(ROOT, "tools", "wheels.lock")
WHEEL_DIR = "wheels"


class Mismatch(Exception):
    """Manifest, lock and wheels/ disagree in a way this script must not paper over."""


def manifest_wheels(manifest=MANIFEST):
    """The manifest's wheel paths, relative to the root, in the manifest's order."""
    with open(manifest, "rb") as f:
        data = tomllib.load(f)
    out = []
    for entry in data.get("wheels", []):
        rel = os.path.normpath(entry)
        if os.path.dirname(rel) != WHEEL_DIR or not rel.endswith(".whl"):
            raise Mismatch(f"{manifest}: wheel {entry!r} must be ./{WHEEL_DIR}/NAME.whl")
        out.append(rel.replace(os.sep, "/"))
    if len(set(out)) != len(out):
        raise Mismatch(f"{manifest}: a wheel is listed twice")
    return out


def read_lock(lock=LOCK):
    """{filename: sha256} from lines `SHA256  FILENAME`; '#' starts a comment."""
    entries = {}
    if not os.path.exists(lock):
        return entries
    with open(lock) as f:
        for n, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.split()
            if len(parts) != 2 or len(parts[0]) != 64:
                raise Mismatch(f"{lock}:{n}: expected 'SHA256  FILENAME', got {line!r}")
            entries[parts[1]] = parts[0].lower()
    return entries


def write_lock(entries, lock=LOCK):
    with open(lock, "w") as f:
        f.write("# sha256 of each wheel blender_manifest.toml lists; rewrite with\n"
                "# `python tools/fetch_wheels.py --relock` after changing that list.\n")
        for name in sorted(entries):
            f.write(f"{entries[name]}  {name}\n")


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def wheel_tags(filename):
    """(name, version, python '3.11', abi, [platform tags]) from a wheel filename."""
    parts = filename[:-len(".whl")].split("-")
    if len(parts) not in (5, 6):
        raise Mismatch(f"not a wheel filename: {filename}")
    name, version, py, abi, plat = parts[0], parts[1], parts[-3], parts[-2], parts[-1]
    if not (py.startswith("cp") and py[2:].isdigit()):
        raise Mismatch(f"{filename}: only CPython-specific wheels are supported, got {py}")
    return name, version, f"{py[2]}.{py[3:]}", abi, plat.split(".")


def lock_vs_manifest(wanted, locked):
    names = {os.path.basename(w) for w in wanted}
    problems = [f"listed in the manifest but not in tools/wheels.lock: {n}"
                for n in sorted(names - set(locked))]
    problems += [f"in tools/wheels.lock but not listed in the manifest: {n}"
                 for n in sorted(set(locked) - names)]
    return problems


def check(root=ROOT, manifest=MANIFEST, lock=LOCK):
    """Every way manifest, lock and wheels/ disagree, as readable lines; empty when they agree."""
    wanted = manifest_wheels(manifest)
    locked = read_lock(lock)
    problems = lock_vs_manifest(wanted, locked)
    for rel in wanted:
        name = os.path.basename(rel)
        path = os.path.join(root, rel)
        if not os.path.exists(path):
            problems.append(f"missing: {rel}")
        elif name in locked and sha256(path) != locked[name]:
            problems.append(f"sha256 differs from tools/wheels.lock: {rel}")
    wheel_dir = os.path.join(root, WHEEL_DIR)
    names = {os.path.basename(w) for w in wanted}
    if os.path.isdir(wheel_dir):
        for extra in sorted(set(os.listdir(wheel_dir)) - names):
            problems.append(f"not listed in the manifest: {WHEEL_DIR}/{extra}")
    return problems


def pip_download(filename, dest, expect_sha=None):
    """Download exactly `filename` from the index into dest; return its path."""
    name, version, py, abi, plats = wheel_tags(filename)
    with tempfile.TemporaryDirectory(dir=dest) as tmp:
        req = os.path.join(tmp, "req.txt")
        with open(req, "w") as f:
            f.write(f"{name}=={version}")
            if expect_sha:
                f.write(f" --hash=sha256:{expect_sha}")
            f.write("\n")
        cmd = [sys.executable, "-m", "pip", "download", "-q", "--disable-pip-version-check",
               "--no-deps", "--only-binary=:all:", "--implementation", "cp",
               "--python-version", py, "--abi", abi, "-d", tmp, "-r", req]
        for p in plats:
            cmd += ["--platform", p]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise Mismatch(f"pip could not download {filename}:\n{r.stdout}{r.stderr}")
        got = [f for f in os.listdir(tmp) if f.endswith(".whl")]
        if got != [filename]:
            raise Mismatch(f"asked pip for {filename}, got {got}: fix the manifest's filename")
        final = os.path.join(dest, filename)
        os.replace(os.path.join(tmp, filename), final)
    return final


def fetch(root=ROOT, manifest=MANIFEST, lock=LOCK, relock=False, log=print):
    wanted = manifest_wheels(manifest)
    locked = read_lock(lock)
    if not relock and (problems := lock_vs_manifest(wanted, locked)):
        raise Mismatch("\n".join(problems) + "\nrun `python tools/fetch_wheels.py --relock`"
                       " if the manifest's list changed on purpose")
    wheel_dir = os.path.join(root, WHEEL_DIR)
    os.makedirs(wheel_dir, exist_ok=True)
    names = [os.path.basename(w) for w in wanted]
    # wheels/ holds only what this script put there; anything else would be one more file for
    # `make build` to trip over, so it goes.
    for extra in sorted(set(os.listdir(wheel_dir)) - set(names)):
        log(f"fetch_wheels: removing {WHEEL_DIR}/{extra} (not in the manifest)")
        p = os.path.join(wheel_dir, extra)
        shutil.rmtree(p) if os.path.isdir(p) else os.remove(p)
    new_lock = {}
    fetched = 0
    for name in names:
        path = os.path.join(wheel_dir, name)
        want = locked.get(name)
        if os.path.exists(path) and want and sha256(path) == want:
            new_lock[name] = want
            continue
        if os.path.exists(path):
            log(f"fetch_wheels: {name} does not match the lock, downloading again")
            os.remove(path)
        pip_download(name, wheel_dir, expect_sha=want)
        fetched += 1
        new_lock[name] = sha256(path)
        if want and new_lock[name] != want:  # pip checks too; this guards a misbehaving index
            os.remove(path)
            raise Mismatch(f"{name}: downloaded sha256 {new_lock[name]} != locked {want}")
    if relock:
        write_lock(new_lock, lock)
        log(f"fetch_wheels: wrote {os.path.relpath(lock, root)} ({len(new_lock)} wheels)")
    if problems := check(root, manifest, lock):
        raise Mismatch("\n".join(problems))
    log(f"fetch_wheels: {len(names)} wheels in {WHEEL_DIR}/ match the manifest"
        + (f" ({fetched} downloaded)" if fetched else ""))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--check", action="store_true", help="verify only, no network")
    g.add_argument("--relock", action="store_true", help="rewrite tools/wheels.lock")
    args = ap.parse_args(argv)
    try:
        if args.check:
            if problems := check():
                raise Mismatch("\n".join(problems))
            print("fetch_wheels: manifest, tools/wheels.lock and wheels/ agree")
        else:
            fetch(relock=args.relock)
    except Mismatch as e:
        print(f"fetch_wheels: ERROR: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
