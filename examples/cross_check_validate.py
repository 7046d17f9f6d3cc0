"""Check an importer's result against a cross-check folder of `cargo xtask cross-check`.

    cargo xtask cross-check --validate FOLDER RESULT.csv
    python examples/cross_check_validate.py FOLDER RESULT.csv     (the same, with fmpy installed)

FOLDER is one folder of target/cross-check/fmus (it holds <Model>_ref.csv and <Model>_ref.opt);
RESULT.csv is what your importer recorded: a time column and the reference's variables. An FMI
3.0 array may be written as fmpy's `write_csv` writes it (the elements separated by spaces in
one cell, column `phi`) or flattened into one column per element, named `phi[1]`, `phi_1` or
`phi.1`. The check is fmpy's own, `fmpy.cross_check.validate_result` between the folder's
StartTime and StopTime: the result passes when, for every reference signal, fewer than 10 % of
its samples leave a band of 10 % of the signal's range around the reference. fmpy's validator
reads one number per column, so both files are read here into one column per element first
(array cells split, flattened names mapped to `name[i]`).

Exit status: 0 when the result passes, 1 when it does not (the message says which signal), 2
when an argument or a file is unusable (the message names it and the line).
"""
import argparse
import csv
import re
import sys
from pathlib import Path

import numpy as np
from fmpy.cross_check import validate_result
from fmpy.util import read_ref_opt_file

# An array element's column name flattened by an importer: `phi[1]`, `phi_1` or `phi.1`.
FLATTENED = re.compile(r"^(?P<base>.+?)(?:\[(?P<bracket>\d+)\]|_(?P<underscore>\d+)|\.(?P<dot>\d+))$")


class UnusableInput(Exception):
    """A file or argument the check cannot read; the message names it."""


def read_table(path):
    """A cross-check CSV as a structured array with one float column per element: a cell with
    one number gives the column `name`, a cell with k numbers separated by spaces (an FMI 3
    array, as fmpy writes it) the columns `name[1]` ... `name[k]`. The time column comes first.
    Errors name the file and its line (1-based, the header being line 1)."""
    path = Path(path)
    try:
        with open(path, newline="") as file:
            reader = csv.reader(file)
            header = next(reader, None)
            rows = [(reader.line_num, row) for row in reader if any(cell.strip() for cell in row)]
    except OSError as e:
        raise UnusableInput(f"cannot read {path}: {e.strerror}") from None
    if not header:
        raise UnusableInput(f"{path}: empty file, no header line")
    names = [name.strip().strip('"') for name in header]
    times = [k for k, name in enumerate(names) if name.lower() == "time"]
    if not times:
        raise UnusableInput(f"{path}: line 1 has no time column (columns: {', '.join(names)})")
    if len(rows) < 2:
        raise UnusableInput(f"{path}: a result needs at least two rows, it has {len(rows)}")
    sizes = [len(cell.split()) for cell in rows[0][1]]
    values = []
    for line, row in rows:
        if len(row) != len(names):
            raise UnusableInput(f"{path}: line {line} has {len(row)} cells, the header {len(names)}")
        parsed = []
        for name, size, cell in zip(names, sizes, row):
            parts = cell.split()
            if len(parts) != size:
                raise UnusableInput(
                    f"{path}: line {line}, column {name}: {len(parts)} numbers, line {rows[0][0]} has {size}")
            try:
                numbers = [float(p) for p in parts]
            except ValueError:
                raise UnusableInput(f"{path}: line {line}, column {name}: {cell!r} is not a number") from None
            if not all(np.isfinite(numbers)):
                raise UnusableInput(f"{path}: line {line}, column {name}: {cell!r} is not finite")
            parsed.append(numbers)
        values.append(parsed)
    order = times[:1] + [k for k in range(len(names)) if k != times[0]]
    fields, columns = [], []
    for k in order:
        for i in range(sizes[k]):
            fields.append(names[k] if sizes[k] == 1 else f"{names[k]}[{i + 1}]")
            columns.append([row[k][i] for row in values])
    return structured(fields, columns, path)


def structured(fields, columns, source):
    """A structured float array from column names and their values; two columns of one name
    are an error naming `source`."""
    seen = set()
    for name in fields:
        if name in seen:
            raise UnusableInput(f"{source}: two columns give {name}")
        seen.add(name)
    table = np.zeros(len(columns[0]), dtype=[(name, np.float64) for name in fields])
    for name, column in zip(fields, columns):
        table[name] = column
    return table


def flattened(result):
    """A structured array (fmpy's simulate_fmu result, FMI 3 arrays as array fields) with each
    array field split into the columns `name[1]` ... `name[k]`."""
    fields, columns = [], []
    for name in result.dtype.names:
        values = result[name]
        if values.ndim == 1:
            fields.append(name)
            columns.append(values)
        else:
            for i in range(values.shape[1]):
                fields.append(f"{name}[{i + 1}]")
                columns.append(values[:, i])
    return structured(fields, columns, "the result")


def named_as_reference(table, reference_names, source):
    """`table` with flattened element columns (`phi_1`, `phi.1`) renamed to the reference's
    `phi[1]`; other columns keep their names."""
    fields = []
    for name in table.dtype.names:
        match = FLATTENED.match(name)
        if name not in reference_names and match:
            index = match["bracket"] or match["underscore"] or match["dot"]
            element = f"{match['base']}[{int(index)}]"
            if element in reference_names:
                name = element
        fields.append(name)
    return structured(fields, [table[n] for n in table.dtype.names], source)


def reference_of(folder):
    """(model name, reference table, options) of a cross-check folder."""
    folder = Path(folder)
    if not folder.is_dir():
        raise UnusableInput(f"FOLDER {folder}: no such directory (a folder of target/cross-check/fmus)")
    references = sorted(folder.glob("*_ref.csv"))
    if len(references) != 1:
        raise UnusableInput(f"FOLDER {folder}: expected one <Model>_ref.csv, found {len(references)}")
    model = references[0].name[: -len("_ref.csv")]
    options_file = folder / f"{model}_ref.opt"
    if not options_file.is_file():
        raise UnusableInput(f"FOLDER {folder}: no {options_file.name}")
    return model, read_table(references[0]), read_ref_opt_file(str(options_file))


def check(folder, result):
    """fmpy's `validate_result` of `result` against the folder's reference: None when it
    passes, else fmpy's account of the first signal that does not. `result` is a CSV path or
    a structured array as fmpy's `simulate_fmu` returns it."""
    _, reference, options = reference_of(folder)
    if isinstance(result, np.ndarray):
        table, source = flattened(result), "the result"
    else:
        table, source = read_table(result), result
    table = named_as_reference(table, set(reference.dtype.names), source)
    return validate_result(result=table, reference=reference, t_start=options["StartTime"],
                           t_stop=options["StopTime"])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a cross-check folder (holds <Model>_ref.csv and <Model>_ref.opt)")
    parser.add_argument("result", type=Path, help="your importer's result CSV")
    args = parser.parse_args(argv)
    try:
        model, reference, _ = reference_of(args.folder)
        if not args.result.is_file():
            raise UnusableInput(f"RESULT.csv {args.result}: no such file")
        problem = check(args.folder, args.result)
    except UnusableInput as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    signals = len(reference.dtype.names) - 1
    if problem is not None:
        print(f"FAIL: {args.result} against {model}_ref.csv: {problem} "
              "(fmpy.cross_check.validate_result; array elements as name[i], or as name_i, name.i "
              "or one cell of space-separated numbers)", file=sys.stderr)
        return 1
    print(f"PASS: {args.result} matches {model}_ref.csv of {args.folder} in all {signals} signals "
          "(fmpy.cross_check.validate_result)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
