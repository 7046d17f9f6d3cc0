"""The 3D animation of any result: one self-contained HTML page (three.js inside, no network).

    python examples/animate.py RESULT.csv [--out FILE.html] [--fmu FILE.fmu] [--set NAME=VALUE ...]

RESULT.csv is a result that fmpy (or any importer) wrote from the plant or closed-loop FMU:
a time column and phi[1], phi[2] (FMI 2 names) or phi (an FMI 3 array, both elements in one
cell as fmpy writes them); phi_des and p are drawn when present (the reference plate and the
muscle colours). The geometry is the FMU's: its start values with --fmu (FMI 2 or FMI 3),
else the model's defaults, and --set plant.NAME=VALUE for a physical parameter of the plant that
the run changed (another name, or a value the model refuses, is an error).

The points are computed by the model's own kinematics in Rust, not here: this script hands the
CSV and the FMU to `cargo xtask animate` (tools/src/animation.rs, with the attachment points,
joint centre and rotation of src/physics/kinematics.rs), which reads the FMU's start values from
its modelDescription.xml. Run from anywhere inside the repository; cargo and npm must be on PATH.
"""
import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("result", type=Path, help="result CSV of the plant or closed-loop FMU")
    parser.add_argument("--out", type=Path, help="page to write (default: RESULT_animation.html)")
    parser.add_argument("--fmu", type=Path, help="take the geometry from this FMU's start values")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a parameter value of the run over the start values (repeatable)")
    parser.add_argument("--title", help="the page's title (default: the CSV's name)")
    args = parser.parse_args(argv)
    if not args.result.is_file():
        parser.error(f"no result file {args.result}")
    if args.fmu is not None and not args.fmu.is_file():
        parser.error(f"no FMU {args.fmu}")
    command = [os.environ.get("CARGO", "cargo"), "xtask", "animate", str(args.result.resolve())]
    if args.out is not None:
        command += ["--out", str(args.out.resolve())]
    if args.fmu is not None:
        command += ["--fmu", str(args.fmu.resolve())]
    for item in args.set:
        command += ["--set", item]
    if args.title:
        command += ["--title", args.title]
    return subprocess.run(command, cwd=ROOT).returncode


if __name__ == "__main__":
    sys.exit(main())
