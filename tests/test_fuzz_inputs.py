"""Property-based tests of the inputs read from files and through the API: CSV files for every
subcommand that reads one, platform (TOML) files, and pose/actuator arrays.

CSV files: headers (missing, repeated, extra, re-cased, padded columns, a BOM), ragged rows,
separators, line endings, encodings (UTF-8, UTF-16, Latin-1, random bytes), comments, empty files.
Platform files: a valid file (src/elastokin/platforms/hou-6pss.toml) mutated — a value replaced
(other types, NaN, inf, huge, tiny, zero, negative), a line deleted or duplicated (missing and
repeated keys), the text truncated, random bytes inserted.  The CLI property is
``fuzz_support.assert_contract``; the API's: a result or an ElastokinError, never another
exception, and every ``ok`` result finite.
"""

from __future__ import annotations

import math
import re
from importlib import resources

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import elastokin as ek
from elastokin.errors import ConfigError, ElastokinError

from .fuzz_support import assert_contract, examples, number_token, run_cli, workdir

POSE = ["x", "y", "z", "rx", "ry", "rz"]
ACT = ["s1", "s2", "s3", "s4", "s5", "s6"]
TRAJ = ["t"] + POSE + ACT


# -- CSV files ------------------------------------------------------------------------------------
@st.composite
def csv_bytes(draw, columns):
    """A CSV file's bytes, near the valid form for ``columns`` or far from it."""
    kind = draw(st.sampled_from(["near"] * 6 + ["empty", "blank", "comments", "bytes"]))
    if kind == "empty":
        return b""
    if kind == "blank":
        return draw(st.sampled_from([b"\n", b"   \n\n", b"\r\n"]))
    if kind == "bytes":
        return draw(st.binary(max_size=200))
    header = list(columns)
    mutation = draw(st.sampled_from(["none"] * 4 + ["drop", "repeat", "extra", "upper", "pad", "shuffle"]))
    if mutation == "drop":
        header.pop(draw(st.integers(0, len(header) - 1)))
    elif mutation == "repeat":
        header.append(draw(st.sampled_from(header)))
    elif mutation == "extra":
        header.append(draw(st.sampled_from(["note", "", "q", "status"])))
    elif mutation == "upper":
        header = [h.upper() for h in header]
    elif mutation == "pad":
        header = [f" {h} " for h in header]
    elif mutation == "shuffle":
        header = draw(st.permutations(header))
    sep = draw(st.sampled_from([","] * 5 + [";", "\t", " ", ", "]))
    cell = st.one_of(
        st.floats(-6, 6).map(repr), st.floats(-6, 6).map(repr), number_token.filter(lambda t: sep not in t)
    )
    rows = []
    for _ in range(draw(st.integers(0, 5))):
        width = len(header) + draw(st.sampled_from([0, 0, 0, 0, -1, 1, -len(header)]))
        rows.append(sep.join(draw(cell) for _ in range(max(width, 0))))
    lines = [sep.join(header)] + rows
    if kind == "comments" or draw(st.booleans()):
        lines.insert(draw(st.integers(0, len(lines))), "# a comment")
    eol = draw(st.sampled_from(["\n", "\n", "\r\n", "\r"]))
    text = eol.join(lines) + draw(st.sampled_from([eol, ""]))
    encoding = draw(st.sampled_from(["utf-8"] * 4 + ["utf-8-sig", "utf-16", "latin-1"]))
    data = (
        text.encode(encoding, errors="replace")
        if encoding != "latin-1"
        else (text + "# é\n").encode("latin-1", "replace")
    )
    if draw(st.integers(0, 9)) == 0:  # a stray byte somewhere
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=3)) + data[at:]
    return data


#: Each subcommand that reads a CSV file: its argv (``{csv}`` is the file) and its columns.
CSV_COMMANDS = {
    "ik": (["ik", "--model", "rigid", "--poses", "{csv}", "--output", "out.csv"], POSE),
    "fk": (["fk", "--model", "linear", "--inputs", "{csv}", "--json"], ACT),
    "check": (["check", "--model", "linear", "--poses", "{csv}"], POSE),
    "check-timed": (["check", "--model", "linear", "--poses", "{csv}", "--actuator-velocity", "5"], ["t"] + POSE),
    "waypoints": (["trajectory", "waypoints", "--model", "linear", "--file", "{csv}", "-o", "traj.csv"], POSE),
    "view-trajectory": (["view", "--trajectory", "{csv}", "--max-frames", "2", "-o", "v.html"], TRAJ),
    "view-workspace": (["view", "--workspace", "{csv}", "-o", "v.html"], POSE + ["reachable", "limiting"]),
    "calibrate": (
        ["calibrate", "--model", "linear", "--measurements", "{csv}", "--output", "cal.toml"],
        ACT + ["x", "y", "z"],
    ),
    "sweep": (
        ["sweep", "tolerance", "--samples", "2", "--cluster", "none", "--model", "linear", "--poses", "{csv}"],
        POSE,
    ),
}


@st.composite
def csv_case(draw):
    name = draw(st.sampled_from(sorted(CSV_COMMANDS)))
    argv, columns = CSV_COMMANDS[name]
    return name, argv, draw(csv_bytes(columns))


@settings(max_examples=examples(160))
@given(case=csv_case())
@example(case=("ik", CSV_COMMANDS["ik"][0], "x,y,z,rx,ry,rz\n1,0,0,0,0,0\n".encode("utf-16")))  # bug: UTF-16
@example(case=("fk", CSV_COMMANDS["fk"][0], b"s1,s2,s3,s4,s5,s6\n\xff\xfe0,0,0,0,0,0\n"))  # bug: not UTF-8
@example(case=("ik", CSV_COMMANDS["ik"][0], "\ufeffx,y,z,rx,ry,rz\n1,0,0,0,0,0\n".encode()))  # a BOM (Excel)
# thorough profile (session 3): an inf in a workspace file reached the viewer's arithmetic (a NumPy warning)
@example(
    case=(
        "view-workspace",
        CSV_COMMANDS["view-workspace"][0],
        b"x,y,z,rx,ry,rz,reachable,limiting\n0.0,0.0,0.0,0.0,0.0,inf,1_0\n",
    )
)
def test_csv_inputs(case):
    name, argv, data = case
    with workdir() as d:
        (d / "in.csv").write_bytes(data)
        run = run_cli([a.replace("{csv}", "in.csv") for a in argv], d)
        # ik --output: the batch's report with a status per row, also when a row failed
        keep = {"out.csv"} if name == "ik" and run.code in (1, 3) else ()
        assert_contract(run, keep_on_failure=keep)


def test_csv_with_bom_reads_like_without():
    """A UTF-8 BOM (what spreadsheet programs write) does not hide the first column."""
    with workdir() as d:
        (d / "in.csv").write_bytes("\ufeffx,y,z,rx,ry,rz\n1,0,0,0,0,0\n".encode())
        (d / "plain.csv").write_bytes(b"x,y,z,rx,ry,rz\n1,0,0,0,0,0\n")
        a = run_cli(["ik", "--poses", "in.csv", "--json"], d)
        b = run_cli(["ik", "--poses", "plain.csv", "--json"], d)
    assert a.code == b.code == 0 and a.out == b.out


# -- platform files -----------------------------------------------------------------------------------
VALID = (resources.files("elastokin") / "platforms" / "hou-6pss.toml").read_text(encoding="utf-8")
LINES = VALID.splitlines(keepends=True)
VALUE_LINES = [k for k, line in enumerate(LINES) if "=" in line and not line.lstrip().startswith("#")]
toml_value = st.one_of(
    st.sampled_from(
        ["nan", "inf", "-inf", "+inf", "0", "0.0", "-1", "-0.0", "1e300", "1e-300", "5e-324", "1e308", "-1e308"]
        + ["true", '"text"', "[]", "[1, 2]", "[nan, 0, 0]", "[1e300, 0, 0]", "[0, 0, 0, 0]", "{}", "1979-05-27"]
        + ['{ length = 13.0, diameter = 0.0, material = "duralumin" }', '"beryllium_bronze"', '"nope"']
        + ["[-12.0, -12.0]", "[12.0, -12.0]", "[0.0, 0.0, 0.0]", "[1e-300, 0.0, 0.0]", "[0.5, 0.5, 0.0]"]
    ),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.lists(st.floats(-200, 200).map(repr), min_size=1, max_size=4).map(lambda v: "[" + ", ".join(v) + "]"),
)


@st.composite
def platform_text(draw):
    lines = list(LINES)
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["value"] * 5 + ["delete", "duplicate", "truncate", "bytes", "scale"]))
        k = draw(st.sampled_from(VALUE_LINES))
        if k >= len(lines) or "=" not in lines[k]:  # an earlier deletion moved the lines up
            continue
        key = lines[k].split("=", 1)[0]
        if op == "value":
            lines[k] = f"{key}= {draw(toml_value)}\n"
        elif op == "scale":  # every number on the line times a factor: physical but odd platforms
            f = draw(st.sampled_from([1e-6, 0.5, 1.0000001, 2.0, 1e6]))
            body = lines[k].split("=", 1)[1].split("#")[0]
            try:
                lines[k] = f"{key}= {_scaled(body, f)}\n"
            except ValueError:
                pass
        elif op == "delete":
            del lines[k]
        elif op == "duplicate":
            lines.insert(k, lines[k])
    data = "".join(lines).encode()
    if op == "truncate":
        data = data[: draw(st.integers(0, len(data)))]
    elif op == "bytes":
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=8)) + data[at:]
    return data


def _scaled(body, f):
    body = body.strip()
    if body.startswith("["):
        return "[" + ", ".join(repr(float(v) * f) for v in body.strip("[]").split(",")) + "]"
    if body.startswith("{"):
        raise ValueError(body)
    return repr(float(body) * f)


@settings(max_examples=examples(150))
@given(data=platform_text(), model=st.sampled_from(["linear", "rigid", "nonlinear"]))
@example(data=b'name = "x"\n\xff\xfe\n', model="linear")  # bug: not UTF-8 -> UnicodeDecodeError
@example(data=VALID.replace("diameter = 1.0,", "diameter = 1e-300,").encode(), model="linear")
# found by the thorough profile: an overflow warning from a home position of 1e300 mm
@example(data=re.sub(r"position = \[[^]]*\]", "position = [1e300, 0, 0]", VALID, count=1).encode(), model="linear")
# thorough profile (session 3): a slider direction of [1e300, 0, 0] overflowed its norm (NumPy warning)
@example(
    data=VALID.replace("direction      = [1.0, 0.0, 0.0]", "direction      = [1e300, 0, 0]", 1).encode(), model="linear"
)
def test_platform_files(data, model):
    """Load (API): a Platform or a ConfigError of one line.  Then ik near home (CLI): the contract."""
    check_platform_file(data, model)


def check_platform_file(data: bytes, model: str) -> None:
    """The platform file ``data`` loads (API) or is refused with a ConfigError of one line, and
    ``elastokin ik`` near home on it keeps the CLI's contract (exit 2 when the file is refused)."""
    with workdir() as d:
        path = d / "p.toml"
        path.write_bytes(data)
        try:
            ek.load_platform(path)
        except ConfigError as exc:
            loaded = False
            assert "\n" not in str(exc)
        else:
            loaded = True
        run = run_cli(
            ["ik", "--pose", "0.5", "0", "-0.2", "0.1", "0", "0", "--platform", "p.toml", "--model", model], d
        )
        assert_contract(run)
        if not loaded:
            assert run.code == 2


def test_valid_platform_text_loads():
    """The mutations start from a file that loads (else every case above would be a ConfigError)."""
    with workdir() as d:
        (d / "p.toml").write_text(VALID)
        assert ek.load_platform(d / "p.toml").name == "hou-6pss"


# -- the API: poses and actuator vectors ------------------------------------------------------------
element = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-15, 15),
    st.floats(-15, 15),
    st.sampled_from([1e-300, -5e-324, 1e300, -1.7976931348623157e308, 0.0]),
    st.integers(-(10**20), 10**20),
    st.sampled_from(["1.5", "abc", "", None, 1j, True, [1.0], b"1"]),
)
api_input = st.one_of(
    st.lists(element, min_size=0, max_size=8),
    st.lists(st.lists(element, min_size=5, max_size=7), min_size=0, max_size=4),
    st.lists(st.lists(st.floats(-15, 15), min_size=6, max_size=6), min_size=1, max_size=5).map(np.array),
    st.sampled_from([np.zeros((0, 6)), np.zeros((2, 3, 6)), np.zeros(6, dtype=complex) + 1j, "000000", None, 3.0]),
)


@pytest.fixture(scope="module")
def models(platform):
    return {name: cls(platform) for name, cls in ek.MODELS.items()}


@settings(max_examples=examples(150))
@given(value=api_input, name=st.sampled_from(sorted(ek.MODELS)), forward=st.booleans(), limits=st.booleans())
@example(value=["abc"] * 6, name="linear", forward=False, limits=True)  # bug: bare ValueError
@example(value=np.zeros((0, 6)), name="linear", forward=False, limits=False)  # an empty batch
@example(value=[[0.0] * 5, [0.0] * 6], name="rigid", forward=False, limits=True)  # ragged rows
@example(value=[1j] * 6, name="rigid", forward=True, limits=True)  # bug: bare TypeError
@example(value=[0.0] * 5 + [1.2906638387275483e152], name="linear", forward=True, limits=False)  # loads overflow
@example(value=np.zeros(6, dtype=complex) + 1j, name="linear", forward=True, limits=True)  # bug: imaginary part dropped
def test_api_inputs(models, value, name, forward, limits):
    model = models[name]
    solve = model.solve_forward if forward else model.solve_inverse
    values = model.forward if forward else model.inverse
    try:
        res = solve(value, check_limits=limits)
    except ElastokinError:
        with pytest.raises(ElastokinError):
            values(value, check_limits=limits)
        return
    ok = np.asarray(res.status == ek.Status.OK, dtype=bool)
    assert np.isfinite(res.poses[ok]).all() and np.isfinite(res.actuators[ok]).all()
    assert all(str(r).strip() for r in res.reason[~ok])
    if ok.all():
        out = values(value, check_limits=limits)
        assert np.isfinite(out).all()
    else:
        with pytest.raises(ElastokinError):
            values(value, check_limits=limits)


def test_api_fuzz_reaches_the_solvers(models):
    """The API strategy is not all rejects: a plain batch solves."""
    res = models["rigid"].solve_inverse(np.zeros((3, 6)))
    assert bool(np.all(res.status == ek.Status.OK)) and math.isfinite(float(res.actuators.sum()))
