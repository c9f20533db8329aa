"""Attach a fallback stage to a category model file (by default the bundled one, models/qsn3d-synthetic.npz).

A model's fallback stage (perception/classifier.py, "A fallback stage") names what the model's own sizes set
aside: the knowledge base takes its choice for a cluster no category of the first stage fits
(kb/plausibility.pl, cascade_choice/6). This script writes MODEL's first stage unchanged, bit for bit (its
features, labels, SVC arrays and categories; its settings but for the format version and the fallback's
classes; a file from before sizes were learnt gains the sizes and size settings it loads with), with
FALLBACK as its fallback stage, and checks that it did:

    .venv/bin/python scripts/attach_fallback.py FALLBACK.npz                 # into the bundled model
    .venv/bin/python scripts/attach_fallback.py FALLBACK.npz --model M.npz -o OUT.npz
    .venv/bin/python scripts/attach_fallback.py --detach                     # the bundled model without one

FALLBACK is any model file of the same feature settings and voxel (``qsn3d train`` or
scripts/make_bundled_model.py ``--train-only``); a fallback stage it carries itself is left out. The file is
written to a temporary name beside OUTPUT and moved over it once checked. Bad input: one line on stderr,
exit status 2; a failed check: one line, exit status 1, OUTPUT as it was.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np
from qsn3d.perception.classifier import FALLBACK_PREFIX, CategoryClassifier, ModelFormatError

ROOT = Path(__file__).resolve().parent.parent
BUNDLED = ROOT / "models" / "qsn3d-synthetic.npz"
# Settings a re-save may change: the format version, and which fallback the file carries.
CHANGING_SETTINGS = ("format_version", "fallback")


def attach(model_path: Path, fallback_path: Path | None, output: Path) -> CategoryClassifier:
    """Write ``model_path``'s first stage with ``fallback_path``'s model as its fallback stage (None: none)
    to ``output``, check the first stage came through bit for bit, and return the model written."""
    model = CategoryClassifier.load(model_path)
    fallback = None
    if fallback_path is not None:
        fallback = CategoryClassifier.load(fallback_path)
        fallback.fallback = None  # one level only: a fallback's own fallback is not carried
    model.with_fallback(fallback)
    temporary = output.with_name(f".{output.name}.tmp")
    try:
        model.save(temporary)
        check_first_stage(model_path, temporary)
        written = CategoryClassifier.load(temporary)
        if fallback is not None:
            assert written.fallback is not None
            rows = fallback.training_features_
            if not np.array_equal(written.fallback.predict_proba(rows), fallback.predict_proba(rows)):
                raise RuntimeError("the fallback stage written does not answer as the model it came from")
        os.replace(temporary, output)
    finally:
        temporary.unlink(missing_ok=True)
    return written


def check_first_stage(before: Path, after: Path) -> None:
    """Every entry of ``before``'s first stage is in ``after`` with the same bits (settings: but for
    :data:`CHANGING_SETTINGS`); ``after`` may add a ``categories`` entry ``before`` lacked, which must hold
    the sizes ``before`` was loaded with."""
    with np.load(before, allow_pickle=False) as old, np.load(after, allow_pickle=False) as new:
        first = [name for name in old.files if not name.startswith(FALLBACK_PREFIX)]
        for name in first:
            if name == "settings":
                was, now = (json.loads(str(archive["settings"][()])) for archive in (old, new))
                for key in CHANGING_SETTINGS:
                    was.pop(key, None)
                    now.pop(key, None)
                # A file written before sizes were learnt has no size_settings: the loader's defaults, which
                # the re-saved file states.
                if "size_settings" not in was and "size_settings" in now:
                    if now.pop("size_settings") != vars(CategoryClassifier.load(before).size_settings):
                        raise RuntimeError("the size settings written are not those the model loads with")
                if was != now:
                    raise RuntimeError("the first stage's settings changed")
            elif (old[name].dtype != new[name].dtype or old[name].shape != new[name].shape
                  or old[name].tobytes() != new[name].tobytes()):
                raise RuntimeError(f"the first stage's {name} changed")
        added = {name for name in new.files if not name.startswith(FALLBACK_PREFIX)} - set(first)
        if added - {"categories"}:
            raise RuntimeError(f"new first-stage entries: {', '.join(sorted(added))}")
        if added:
            stored = json.loads(str(new["categories"][()]))
            if stored != CategoryClassifier.load(before).category_info:
                raise RuntimeError("the categories written are not those the model loads with")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     epilog="\n\n".join(__doc__.split("\n\n")[1:]),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("fallback", metavar="FALLBACK", nargs="?", type=Path,
                        help="the model file to carry as the fallback stage")
    parser.add_argument("--model", type=Path, default=BUNDLED, help="the first stage (default: %(default)s)")
    parser.add_argument("-o", "--output", type=Path, help="where to write (default: over --model)")
    parser.add_argument("--detach", action="store_true", help="write the first stage without a fallback stage")
    args = parser.parse_args(argv)
    if (args.fallback is None) != args.detach:
        print("attach_fallback: give FALLBACK or --detach (not both)", file=sys.stderr)
        return 2
    output = args.output or args.model
    try:
        written = attach(args.model, args.fallback, output)
    except (ModelFormatError, ValueError, TypeError) as error:
        print(f"attach_fallback: {error}", file=sys.stderr)
        return 2
    except RuntimeError as error:  # a check failed: nothing was written over OUTPUT
        print(f"attach_fallback: not written: {error}", file=sys.stderr)
        return 1
    stage = "no fallback stage" if written.fallback is None else (
        f"fallback stage of {len(written.fallback.classes_)} classes ({', '.join(written.fallback.classes_)}), "
        f"{len(written.fallback.training_labels_)} views")
    print(f"{output}: first stage of {len(written.classes_)} classes as in {args.model} (checked bit for bit), "
          f"{stage}; {output.stat().st_size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
