"""Enrol a folder of eyes (one sub-folder per eye, as `wfiris evaluate` reads) and identify other images of them.

    python python/examples/enrol_and_identify.py ../shared/data/casia-iris-v1 [--eyes 10] [--db gallery.db]

Each eye is enrolled with its first three images (three templates, the recommended number); every other image is
then identified against the gallery, and the rank-1 rate printed.
"""
import argparse
import pathlib
import tempfile

import wfiris


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=pathlib.Path)
    ap.add_argument("--eyes", type=int, default=10)
    ap.add_argument("--db", type=pathlib.Path, default=None)
    args = ap.parse_args()
    db = args.db or pathlib.Path(tempfile.mkdtemp()) / "gallery.db"
    rec, gallery = wfiris.Recognizer(), wfiris.Gallery(db)
    probes = []
    for eye in sorted(p for p in args.folder.iterdir() if p.is_dir())[: args.eyes]:
        images = sorted(eye.glob("*.jpg")) + sorted(eye.glob("*.png")) + sorted(eye.glob("*.bmp"))
        enrol, rest = images[:3], images[3:]
        templates = [rec.encode_file(p).template for p in enrol]
        gallery.enroll(eye.name, "left", templates, names=[p.name for p in enrol], policy="replace")
        probes += [(eye.name, p) for p in rest]
    right = 0
    for truth, path in probes:
        try:
            best = gallery.identify(rec.encode_file(path).template, rec, top=1)[0]
        except ValueError as e:  # an image refused as an eye
            print(f"{path.name}: {e}")
            continue
        right += best["id"] == truth and best["accepted"]
    print(f"{right} of {len(probes)} probes identified at rank 1 (gallery {db})")


if __name__ == "__main__":
    main()
