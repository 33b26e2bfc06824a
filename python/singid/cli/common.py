"""What every ``singid`` command shares: argument types, the robot options and files, the
analysis options, and the formatting of numbers, vectors and JSON."""

from __future__ import annotations

import argparse
import json
import math
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt

from .._singid import (
    AmbiguousTipError,
    InvalidParameterError,
    LimitViolation,
    NoPathError,
    Robot,
    SingidError,
    UnknownLinkError,
    UnknownRobotError,
    catalog_names,
)

ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


#: Default relative rank tolerance of the analysis (``Robot.analyze``'s ``rank_rtol``).
RANK_RTOL = 1e-4
#: Default near-singular threshold relative to sigma_1 (``Robot.analyze``'s ``threshold``).
NEAR_SINGULAR = 1e-2


FloatArray = npt.NDArray[np.float64]
JsonDict = dict[str, Any]


class CliError(Exception):
    """Bad input to a command: reported as ``singid: error: ...`` with exit status 2."""


# --------------------------------------------------------------------------------------------
# Argument parsing
# --------------------------------------------------------------------------------------------


#: Options whose value is a list of numbers, which may start with a minus sign.
VECTOR_OPTIONS = ("--q", "--range", "--twist")


def floats(text: str) -> list[float]:
    """Parse ``"0.1, 0.2 0.3"`` or ``"[-0.1, 0.2, 0.3]"`` into floats (commas and/or spaces,
    optionally in square brackets)."""
    body = text.strip()
    if body.startswith("[") and body.endswith("]"):
        body = body[1:-1]
    try:
        values = [float(part) for part in body.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text!r}")
    return values


def attach_vector_values(argv: Sequence[str]) -> list[str]:
    """``argv`` with ``--q -1.5,0`` written as ``--q=-1.5,0``.

    argparse takes a separate value that starts with ``-`` for an option unless it is a single
    number; joining it to its option keeps vectors with a negative first entry.
    """
    out: list[str] = []
    k = 0
    while k < len(argv):
        token = argv[k]
        if token in VECTOR_OPTIONS and k + 1 < len(argv) and argv[k + 1].startswith("-"):
            try:
                floats(argv[k + 1])
            except argparse.ArgumentTypeError:
                pass
            else:
                out.append(f"{token}={argv[k + 1]}")
                k += 2
                continue
        out.append(token)
        k += 1
    return out


def catalog_param(text: str) -> tuple[str, float]:
    """Parse a catalog parameter ``KEY=VALUE``."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"the value of {key!r} is not a number") from None


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be positive and finite, got {text}")
    return value


def seed_number(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value < 2**64:
        raise argparse.ArgumentTypeError(f"must be in 0 .. 2**64 - 1, got {value}")
    return value


def fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"must be between 0 and 1, got {value}")
    return value


def joint_range(text: str) -> tuple[float, float]:
    values = floats(text)
    if len(values) != 2 or not all(math.isfinite(v) for v in values) or values[0] >= values[1]:
        raise argparse.ArgumentTypeError(f"expected LO,HI with LO < HI, got {text!r}")
    return values[0], values[1]


DH_FORMAT = """\
DH table files (--dh FILE): one header line, then one line per joint, base to tip. Fields are
separated by commas or by whitespace. Columns, named in the header in any order (case does not
matter):
  type      R (revolute) or P (prismatic); 'revolute'/'prismatic' also work
  a, alpha, d, theta
            the DH parameters; for a revolute joint theta is the offset added to q, for a
            prismatic joint d is
  name      optional: joint names (default joint1, joint2, ...)
  lower, upper
            optional, together: joint limits; an empty field or '-' means unlimited
Lines starting with '#' are comments, except two settings:
  # convention: standard | modified   (default standard: Rz(theta) Tz(d) Tx(a) Rx(alpha);
                                        modified (Craig): Rx(alpha) Tx(a) Rz(theta) Tz(d), row i
                                        holding a_(i-1) and alpha_(i-1))
  # angles: radians | degrees         (default radians; applies to alpha, theta and the limits
                                        of revolute joints)
Lengths are in metres. Example (the UR5):
  type, a, alpha, d, theta
  R, 0, 1.5707963, 0.089159, 0
  R, -0.425, 0, 0, 0
  R, -0.39225, 0, 0, 0
  R, 0, 1.5707963, 0.10915, 0
  R, 0, -1.5707963, 0.09465, 0
  R, 0, 0, 0.0823, 0
"""


def paragraph(text: str) -> str:
    """``text`` wrapped for a help screen (the raw formatter keeps line breaks as written)."""
    return textwrap.fill(text, 92)


def add_robot_options(parser: argparse.ArgumentParser, *, required: bool = False) -> None:
    """The robot options; with ``required`` there is no default robot (a gate must not
    guess it: the command checks that one is given)."""
    title = (
        "robot (required: one of --robot, --urdf, --dh)"
        if required
        else "robot (one of --robot, --urdf, --dh; default: --robot paper)"
    )
    source = parser.add_argument_group(title)
    choice = source.add_mutually_exclusive_group()
    default = "" if required else " (default: paper)"
    choice.add_argument(
        "--robot",
        metavar="NAME",
        help=f"catalog robot, one of {', '.join(catalog_names())}{default}",
    )
    choice.add_argument("--urdf", metavar="FILE", help="load the robot from a URDF file")
    choice.add_argument(
        "--dh", metavar="FILE", help="load the robot from a DH table file (format below)"
    )
    source.add_argument(
        "--param",
        action="append",
        type=catalog_param,
        default=[],
        metavar="KEY=VALUE",
        help="catalog parameter, e.g. a2=0.3 for the paper's robot (repeatable)",
    )
    source.add_argument("--base", metavar="LINK", help="URDF base link (default: the root)")
    source.add_argument("--tip", metavar="LINK", help="URDF tip link (default: the only leaf)")


def add_analysis_options(parser: argparse.ArgumentParser, *, threshold_help: str) -> None:
    parser.add_argument(
        "--task",
        choices=("full", "position", "orientation"),
        help="task rows of the tool point's twist [v; w]: all six, the linear three or the "
        "angular three (default: the robot's task, full for spatial arms)",
    )
    parser.add_argument("--threshold", type=fraction, metavar="T", help=threshold_help)


# --------------------------------------------------------------------------------------------
# Robots and files
# --------------------------------------------------------------------------------------------


def read_text(path: str, what: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CliError(f"cannot read {what} {path}: no such file") from None
    except IsADirectoryError:
        raise CliError(f"cannot read {what} {path}: it is a directory") from None
    except (OSError, UnicodeDecodeError) as err:
        raise CliError(f"cannot read {what} {path}: {err}") from None


def split_fields(line: str) -> list[str]:
    """Fields of a line: comma-separated when it holds a comma, else whitespace-separated."""
    if "," in line:
        return [part.strip() for part in line.split(",")]
    return line.split()


def parse_number(text: str, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise CliError(f"{where}: {text!r} is not a number") from None


DH_REQUIRED = ("type", "a", "alpha", "d", "theta")
DH_OPTIONAL = ("name", "lower", "upper")


def load_dh(path: str) -> Robot:
    """Read a DH table file (format: :data:`DH_FORMAT`)."""
    text = read_text(path, "DH file")
    convention = "standard"
    degrees = False
    header: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            key, sep, value = line[1:].partition(":")
            key, value = key.strip().lower(), value.strip().lower()
            if sep and key == "convention":
                if value not in ("standard", "modified"):
                    raise CliError(
                        f"{path}: line {number}: convention {value!r} is not standard or modified"
                    )
                convention = value
            elif sep and key == "angles":
                if value not in ("radians", "degrees", "rad", "deg"):
                    raise CliError(
                        f"{path}: line {number}: angles {value!r} is not radians or degrees"
                    )
                degrees = value.startswith("deg")
            continue
        fields = split_fields(line)
        if header is None:
            header = [f.lower() for f in fields]
            unknown = [f for f in header if f not in DH_REQUIRED + DH_OPTIONAL]
            missing = [c for c in DH_REQUIRED if c not in header]
            if unknown:
                raise CliError(
                    f"{path}: line {number}: unknown column {unknown[0]!r} in the header "
                    f"(columns: {', '.join(DH_REQUIRED + DH_OPTIONAL)})"
                )
            if missing:
                raise CliError(
                    f"{path}: line {number}: the header lacks column(s) {', '.join(missing)} "
                    f"(it must name {', '.join(DH_REQUIRED)})"
                )
            if len(set(header)) != len(header):
                raise CliError(f"{path}: line {number}: a column is named twice in the header")
            if ("lower" in header) != ("upper" in header):
                raise CliError(f"{path}: line {number}: give both lower and upper, or neither")
            continue
        if len(fields) != len(header):
            raise CliError(
                f"{path}: line {number}: expected {len(header)} fields "
                f"({', '.join(header)}), got {len(fields)}"
            )
        rows.append((number, fields))
    if header is None or not rows:
        raise CliError(f"{path}: no DH rows (expected a header line, then one line per joint)")
    column = {name: i for i, name in enumerate(header)}
    scale = math.pi / 180.0 if degrees else 1.0
    a: list[float] = []
    alpha: list[float] = []
    d: list[float] = []
    theta: list[float] = []
    types: list[str] = []
    names: list[str] = []
    limits: list[list[float]] = []
    for number, fields in rows:
        where = f"{path}: line {number}"
        kind = fields[column["type"]].lower()
        if kind not in ("r", "p", "revolute", "prismatic"):
            raise CliError(f"{where}: type {fields[column['type']]!r} is not R or P")
        revolute = kind.startswith("r")
        types.append("revolute" if revolute else "prismatic")
        a.append(parse_number(fields[column["a"]], f"{where}, column a"))
        alpha.append(parse_number(fields[column["alpha"]], f"{where}, column alpha") * scale)
        d.append(parse_number(fields[column["d"]], f"{where}, column d"))
        theta.append(parse_number(fields[column["theta"]], f"{where}, column theta") * scale)
        if "name" in column:
            names.append(fields[column["name"]])
        if "lower" in column:
            bounds = []
            for key, unlimited in (("lower", -math.inf), ("upper", math.inf)):
                cell = fields[column[key]]
                bound = (
                    unlimited if cell in ("", "-") else parse_number(cell, f"{where}, column {key}")
                )
                bounds.append(bound * scale if revolute and math.isfinite(bound) else bound)
            limits.append(bounds)
    return Robot.from_dh(
        a,
        alpha,
        d,
        theta,
        joint_types=types,
        convention="modified" if convention == "modified" else "standard",
        names=names or None,
        limits=limits or None,
        name=Path(path).stem,
    )


def _load_urdf(args: argparse.Namespace) -> Robot:
    """``Robot.from_urdf`` with its errors told in terms of ``--urdf``, ``--base`` and ``--tip``."""
    try:
        return Robot.from_urdf(args.urdf, base=args.base, tip=args.tip)
    except AmbiguousTipError as err:
        message = str(err).replace("`tip`", "--tip LINK")
        raise CliError(f"{args.urdf}: {message}") from None
    except UnknownLinkError as err:
        named = [f"{flag} {link}" for flag, link in _link_flags(args) if f"'{link}'" in str(err)]
        raise CliError(f"{', '.join(named) or '--urdf'} ({args.urdf}): {err}") from None
    except NoPathError as err:
        flags = ", ".join(f"{flag} {link}" for flag, link in _link_flags(args)) or "--urdf"
        raise CliError(f"{flags} ({args.urdf}): {err}") from None
    except SingidError as err:
        raise CliError(f"--urdf {args.urdf}: {err}") from None


def _link_flags(args: argparse.Namespace) -> list[tuple[str, str]]:
    """The ``--base`` and ``--tip`` options given, with their links."""
    return [(flag, link) for flag, link in (("--base", args.base), ("--tip", args.tip)) if link]


def load_robot(args: argparse.Namespace) -> Robot:
    """The robot that the options name; errors name the options."""
    if (args.urdf is not None or args.dh is not None) and args.param:
        raise CliError("--param applies to catalog robots, not to --urdf or --dh")
    if args.urdf is None and (args.base is not None or args.tip is not None):
        raise CliError("--base and --tip apply to --urdf only")
    if args.urdf is not None:
        return _load_urdf(args)
    if args.dh is not None:
        return load_dh(args.dh)
    name = args.robot or "paper"
    try:
        return Robot.catalog(name, **dict(args.param))
    except UnknownRobotError as err:
        raise CliError(f"--robot {name}: {err}") from None
    except InvalidParameterError as err:
        given = " ".join(f"--param {key}={value:g}" for key, value in args.param)
        raise CliError(f"{given}: {err}") from None


def configuration(robot: Robot, values: Sequence[float], flag: str) -> FloatArray:
    """The joint values given with ``flag``, checked against ``robot``."""
    q = np.asarray(values, dtype=np.float64)
    if q.shape != (robot.dof,):
        raise CliError(
            f"{flag} has {q.size} value(s), expected {robot.dof} (one per joint of '{robot.name}')"
        )
    bad = np.flatnonzero(~np.isfinite(q))
    if bad.size:
        raise CliError(f"{flag} must be finite, but entry {bad[0] + 1} is {q[bad[0]]}")
    return q


def checked_options(robot: Robot, args: argparse.Namespace) -> dict[str, Any]:
    """The analysis options of ``--task`` and ``--threshold``, checked against ``robot``."""
    options = analysis_options(args)
    try:
        robot.analyze(sample_configuration(robot), **options)
    except InvalidParameterError as err:
        message = str(err)
        if message.startswith("invalid task"):
            raise CliError(f"--task {args.task}: {message}") from None
        if "threshold" in message:
            raise CliError(f"--threshold {args.threshold:g}: {message}") from None
        raise
    return options


def sample_configuration(robot: Robot) -> FloatArray:
    """A fixed, generic configuration inside the joint limits: ``0.3 + 0.1·i`` for joint ``i``,
    or, where that is outside the limits, the middle of a bounded range (0.3 inside a
    half-bounded one)."""
    q = np.arange(robot.dof, dtype=np.float64) * 0.1 + 0.3
    for i, (lower, upper) in enumerate(robot.limits):
        if lower <= q[i] <= upper:
            continue
        if np.isfinite(lower) and np.isfinite(upper):
            q[i] = 0.5 * (lower + upper)
        else:
            q[i] = lower + 0.3 if np.isfinite(lower) else upper - 0.3
    return q


def analysis_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments shared by the analysis calls."""
    return {"task": args.task, "threshold": args.threshold}


# --------------------------------------------------------------------------------------------
# Formatting
# --------------------------------------------------------------------------------------------


def clean(x: float) -> float:
    """``x`` without a negative zero or a rounding residue below 5e-13 of scale 1."""
    return 0.0 if abs(x) < 5e-13 else float(x)


def num(x: float, digits: int = 4) -> str:
    """A number in ``digits`` significant digits."""
    if not math.isfinite(x):
        return str(x)
    return f"{x + 0.0:.{digits}g}"


def labelled(names: Sequence[str], values: Sequence[float] | FloatArray, digits: int = 3) -> str:
    parts = [f"{name} {clean(v):+.{digits}f}" for name, v in zip(names, values)]
    return "[" + ", ".join(parts) + "]"


def wrap(prefix: str, text: str, indent: int, width: int = 100) -> list[str]:
    """``prefix + text`` wrapped at ", " boundaries, continuation lines indented."""
    lines: list[str] = []
    current = prefix
    for i, part in enumerate(text.split(", ")):
        piece = part if i == 0 else ", " + part
        if len(current) + len(piece) > width and current.strip():
            lines.append(current.rstrip() + ("," if i else ""))
            current = " " * indent + part
        else:
            current += piece
    lines.append(current)
    return lines


def jsonable(value: Any) -> Any:
    """``value`` with arrays as lists and non-finite floats as ``None``."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def print_json(document: JsonDict, out: TextIO) -> None:
    print(json.dumps(jsonable(document), indent=2, ensure_ascii=False), file=out)


class ProgressBar:
    """A progress bar on a terminal stream: ``progress(done, total)`` redraws it."""

    def __init__(self, stream: TextIO, label: str, width: int = 30) -> None:
        self.stream = stream
        self.label = label
        self.width = width
        self.drawn = False

    def __call__(self, done: int, total: int) -> None:
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {done}/{total}")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        """Erase the bar."""
        if self.drawn:
            self.stream.write("\r" + " " * (len(self.label) + self.width + 24) + "\r")
            self.stream.flush()


def violations_json(violations: Sequence[LimitViolation]) -> list[JsonDict]:
    """The joints outside their limits, as JSON objects (joint, name, value, lower, upper)."""
    return [
        {"joint": v.joint, "name": v.name, "value": v.value, "lower": v.lower, "upper": v.upper}
        for v in violations
    ]


def limit_warning(violations: Sequence[LimitViolation]) -> str | None:
    """One line naming the joints outside their limits, or ``None`` when there is none."""
    if not violations:
        return None
    joints = ", ".join(
        f"{v.name} = {num(v.value)} (limits {num(v.lower)} .. {num(v.upper)})" for v in violations
    )
    return f"outside the robot's joint limits: {joints}"


def robot_json(robot: Robot) -> JsonDict:
    return {
        "name": robot.name,
        "dof": robot.dof,
        "joint_names": robot.joint_names,
        "joint_types": robot.joint_types,
    }
