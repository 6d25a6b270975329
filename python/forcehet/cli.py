"""The `forcehet` command line.

forcehet reproduce --scale tiny|quick|paper|study|paths [--out DIR] [--workers N]
                   [--estimate [--no-probe]] [--scheduler ADDRESS] [--only PREFIX ...]
forcehet run PROTOCOL [options] | forcehet run --scene FILE.toml
forcehet figures STORE [--out DIR]
forcehet validate STORE [STORE ...] [--out FILE]
forcehet show | verify | pack | view STORE ...
forcehet demo

Bad input (an unknown scale, protocol or label, a store of another version or a corrupted
file, a folder that cannot be written, a record that cannot be written) ends with a one-line
error and exit status 2; nothing already stored is lost. SIGINT (Ctrl-C) or SIGTERM stops a
command within seconds, with one line saying what was kept and exit status 130 or 143.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
from pathlib import Path

log = logging.getLogger("forcehet")


class UsageError(ValueError):
    """A command-line problem reported as one line with exit status 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (no usage block) and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see --help)\n")


#: Parameters of `run` (command-line option or scene key) and the Python types they take.
_RUN_TYPES = {
    "cells": (int, list),
    "n": (int,),
    "label": (str,),
    "fraction": (int, float),
    "phi": (int, float),
    "seed": (int,),
    "method": (str,),
}
_RUN_TYPE_NAMES = {
    "cells": "an integer or a list of three integers",
    "n": "an integer",
    "label": "a string",
    "fraction": "a number",
    "phi": "a number",
    "seed": "an integer",
    "method": "a string",
}
#: The parameters each protocol of `run` cannot do without.
_RUN_REQUIRED = {
    "vacancies": ("cells",),
    "bidisperse": ("cells",),
    "amorphous": ("n", "phi"),
    "sediment": (),
    "sediment_amorphous": ("cells",),
    "glass": ("n",),
    "melted_crystal": ("cells",),
}
#: The registered protocols (forcehet.protocols.PROTOCOLS) that `run` offers: all but
#: `jammed`, whose targets have no command-line options yet.
PROTOCOL_KINDS = tuple(_RUN_REQUIRED)


def _writable_dir(path: str) -> Path:
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UsageError(f"--out {path}: cannot create the folder ({err.strerror})") from None
    if not os.access(p, os.W_OK):
        raise UsageError(f"--out {path}: the folder is not writable")
    return p


def _cmd_demo(args) -> int:
    from forcehet.study.demo import demo

    r = demo(cells=args.cells, fraction=args.fraction, seed=args.seed, method=args.method)
    print(
        f"fcc {args.cells}^3 cells, {r['removed']} of {r['n'] + r['removed']} removed "
        f"(seed {r['seed']}), back to phi = 0.742, {r['method']}: {r['stopped_by']} after "
        f"{r['steps']} steps, max |F| = {r['max_force']:.2e}, {r['wall_time']:.2f} s"
    )
    print(
        f"z = {r['z_mean']:.4f}  delta z = {r['delta_z']:.4f}  "
        f"rattlers = {100 * r['rattler_fraction']:.2f}%"
    )
    print(f"pressure = {r['pressure']:.6e}  energy/N = {r['energy_per_particle']:.6e}")
    q = "  ".join(f"{k}: {v:.3f}" for k, v in r["f_quantiles"].items())
    print(f"P(f), f = F/<F>: std {r['f_std']:.3f}; quantiles {q}")
    return 0


def _check_scheduler(address: str) -> None:
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise UsageError(
            f"--scheduler {address}: needs the Dask 'distributed' package, which is not "
            "installed (pip install 'dask[distributed]'); without --scheduler the run uses "
            "local processes"
        ) from None


def _cmd_reproduce(args) -> int:
    from forcehet.study.plan import ALL_SCALES
    from forcehet.study.reproduce import reproduce

    if args.scale not in ALL_SCALES:
        raise UsageError(f"--scale must be one of {list(ALL_SCALES)}, got {args.scale!r}")
    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if args.only is not None:
        from forcehet.study.plan import jobs, scale, select

        try:
            select(jobs(scale(args.scale)), args.only)
        except ValueError as err:
            raise UsageError(f"--{err} of scale {args.scale!r}") from None
    if args.estimate:
        from forcehet.study.costs import format_estimate
        from forcehet.study.reproduce import STORE_NAME, estimate

        store = Path(args.out) / STORE_NAME
        print(f"scale {args.scale}: the jobs not yet in {store}, by the cost model")
        est = estimate(
            args.scale, store, workers=args.workers, only=args.only, probe=not args.no_probe
        )
        print(format_estimate(est))
        return 0
    if args.scheduler is not None:
        _check_scheduler(args.scheduler)
    out = _writable_dir(args.out)
    s = reproduce(
        args.scale,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        quiet=args.quiet,
        only=args.only,
    )
    print(f"{len(s['figures']) // 2} figures in {out / 'figures'}; summary in {out / 'summary.md'}")
    for name, why in s["skipped"]:
        print(f"forcehet: {name} not drawn: {why}", file=sys.stderr)
    # The scale's figures are all promised; with --only, those the jobs run have data for.
    if args.only is not None:
        return 0 if s["figures"] else 1
    return 1 if s["skipped"] else 0


def _scene_from_args(args) -> tuple:
    if args.scene:
        try:
            import tomllib
        except ModuleNotFoundError:  # Python < 3.11
            import tomli as tomllib
        try:
            scene = tomllib.loads(Path(args.scene).read_text())
        except (OSError, tomllib.TOMLDecodeError) as err:
            raise UsageError(f"--scene {args.scene}: {err}") from None
        kind = scene.pop("protocol", None)
        if kind is None:
            raise UsageError(f"--scene {args.scene}: no 'protocol' key")
        if not isinstance(kind, str):
            raise UsageError(
                f"--scene {args.scene}: 'protocol' must be a string, got {type(kind).__name__}"
            )
        _check_params(kind, scene, f"--scene {args.scene}: key ")
        return kind, scene
    params = {
        k: v
        for k, v in (
            ("cells", args.cells),
            ("n", args.n),
            ("label", args.label),
            ("fraction", args.fraction),
            ("phi", args.phi),
            ("seed", args.seed),
            ("method", args.method),
        )
        if v is not None
    }
    _check_params(args.protocol, params, "--")
    return args.protocol, params


def _check_params(kind, params: dict, where: str) -> None:
    """Names and types of the parameters of `run` (before anything is computed)."""
    if kind not in PROTOCOL_KINDS:
        raise UsageError(f"protocol must be one of {list(PROTOCOL_KINDS)}, got {kind!r}")
    for name, value in params.items():
        if name not in _RUN_TYPES:
            raise UsageError(f"{where}{name}: unknown parameter; accepted: {list(_RUN_TYPES)}")
        types = _RUN_TYPES[name]
        ok = isinstance(value, types) and not isinstance(value, bool)
        if ok and isinstance(value, list):
            ok = len(value) == 3 and all(
                isinstance(c, int) and not isinstance(c, bool) for c in value
            )
        if not ok:
            want = _RUN_TYPE_NAMES[name]
            raise UsageError(f"{where}{name} must be {want}, got {value!r}")
    for name in _RUN_REQUIRED[kind]:
        if name not in params:
            raise UsageError(f"{where}{name} is required by protocol {kind} (missing)")


def _check_store(path: str, key: str) -> bool:
    """Open (or create) the store of `run --store` and check that `key` is free, before
    computing; returns whether the store was created now."""
    from forcehet.store.results import Store

    existed = Path(path).exists()
    with Store(path, mode="a") as store:
        taken = key in store
    if taken:
        raise UsageError(f"--store {path}: already holds {key}; give another --key")
    return not existed


def _default_key(kind: str, params: dict) -> str:
    """run/<protocol>/<label>-<the other parameters given>/seed<k>, e.g.
    run/vacancies/C6-cells8-methodcg/seed3 or run/sediment/cells3x3x10-fraction0.06/seed0
    ("defaults" when nothing but the seed was given), so that runs that differ in any
    parameter get different keys."""

    def text(value) -> str:
        if isinstance(value, (list, tuple)):
            return "x".join(text(v) for v in value)
        return str(value)

    parts = [text(params["label"])] if params.get("label") else []
    parts += [
        f"{name}{text(value)}"
        for name, value in sorted(params.items())
        if name not in ("seed", "label")
    ]
    what = "-".join(parts).replace("/", "_") or "defaults"
    return f"run/{kind}/{what}/seed{params['seed']}"


def _cmd_run(args) -> int:
    from forcehet.store.results import Store
    from forcehet.study.jobs import run_job
    from forcehet.study.plan import Job

    kind, params = _scene_from_args(args)
    label = params.get("label")
    if label is not None:
        from forcehet.protocols.labels import LABELS

        if label not in LABELS:
            raise UsageError(f"--label must be one of {list(LABELS)}, got {label!r}")
    params.setdefault("seed", 0)
    key = args.key or _default_key(kind, params)
    created = _check_store(args.store, key) if args.store else False
    try:
        rec = run_job(Job(key, kind, params))
    except BaseException:
        if created:  # nothing was stored: leave no empty store behind
            Path(args.store).unlink(missing_ok=True)
        raise
    obs = rec["observables"]
    print(
        f"{key}: N = {rec['packing'].n}, z = {obs['z_mean']:.4f}, delta z = "
        f"{obs['delta_z']:.4f}, rattlers = {obs['rattler_fraction']:.4f}, "
        f"p = {obs['pressure']:.6e}, converged = {rec['relaxation'].get('converged')}"
    )
    if args.store:
        with Store(args.store, mode="a") as store:
            store.write(
                key,
                packing=rec["packing"],
                contacts=rec["contacts"],
                observables=obs,
                relaxation=rec["relaxation"],
                metadata=rec["metadata"],
            )
        print(f"stored as {key} in {args.store}")
    return 0


def _cmd_figures(args) -> int:
    from forcehet.study.reproduce import draw

    if not Path(args.store).is_file():
        raise UsageError(f"store {args.store}: no such file")
    out = _writable_dir(args.out or str(Path(args.store).parent))
    s = draw(Path(args.store), out, {"scale": "from store", "version": "", "time": ""})
    print(f"{len(s['figures']) // 2} figures in {out / 'figures'}")
    # A store holds the data of some figures (a scale's, a single run's): the others are
    # listed, and only a store that gives no figure at all is a failure.
    for name, why in s["skipped"]:
        print(f"forcehet: {name} not drawn: {why}", file=sys.stderr)
    return 0 if s["figures"] else 1


def _cmd_show(args) -> int:
    from forcehet.store.results import Store

    with Store(args.store, mode="r") as store:
        listing = store.listing()
    print(f"{args.store}: {len(listing)} configurations")
    for key, item in listing.items():
        meta = item["metadata"]
        print(
            f"  {key}  kind={meta.get('kind')}  seed={meta.get('seed')}  N={item['n']}  "
            f"contacts={item['n_contacts']}"
        )
    return 0


def _cmd_view(args) -> int:
    from forcehet.figures.network import draw_force_network
    from forcehet.store.results import Store
    from forcehet.system.contact_network import contacts

    with Store(args.store, mode="r") as store:
        if not store.has(args.key):
            raise UsageError(f"store {args.store}: no configuration {args.key!r} (see `show`)")
        packing = store.read(args.key).packing
    out = Path(args.out or f"{args.key.replace('/', '_')}.png")
    _writable_dir(str(out.parent))
    draw_force_network(packing, contacts(packing), out, view=args.view)
    print(f"force network of {args.key} in {out}")
    return 0


def _cmd_verify(args) -> int:
    from forcehet.store.results import Store

    with Store(args.store, mode="r") as store:
        damaged = store.verify()
        total = len(store)
    for key, error in damaged.items():
        print(f"  {key}: {error}")
    print(f"{args.store}: {total - len(damaged)} of {total} records intact")
    return 1 if damaged else 0


def _cmd_pack(args) -> int:
    from forcehet.store.results import Store

    _writable_dir(str(Path(args.dest).parent))
    with Store(args.store, mode="r") as store:
        store.pack(args.dest)
        total = len(store)
    print(f"{total} records packed into {args.dest} (one read-only file)")
    return 0


def _cmd_validate(args) -> int:
    from forcehet.study.validation import write_report

    for store in args.store:
        if not Path(store).is_file():
            raise UsageError(f"store {store}: no such file")
    out = Path(args.out or Path(args.store[0]).parent / "validation.md")
    _writable_dir(str(out.parent))
    command = "forcehet validate " + " ".join(args.store)
    report = write_report([Path(s) for s in args.store], out, command=command)
    print(f"validation report in {out} ({len(report.get('claims', report))} claims)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from forcehet.relax.minimizers import METHODS
    from forcehet.study.plan import ALL_SCALES, DESCRIPTIONS

    ap = _Parser(
        prog="forcehet", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    # --quiet and --verbose before or after the subcommand; SUPPRESS keeps a subcommand that
    # was not given them from resetting what was given before it.
    common = argparse.ArgumentParser(add_help=False)
    for parser, default in ((ap, False), (common, argparse.SUPPRESS)):
        parser.add_argument(
            "--quiet", action="store_true", default=default, help="no progress bars, warnings only"
        )
        parser.add_argument("--verbose", action="store_true", default=default, help="debug logging")
    sub = ap.add_subparsers(dest="command", required=True)

    r = sub.add_parser(
        "reproduce",
        parents=[common],
        help="every configuration, all ten figures, the summary",
        formatter_class=argparse.RawTextHelpFormatter,
    )
    r.add_argument(
        "--scale",
        default="quick",
        choices=ALL_SCALES,
        help="how big (default: quick):\n"
        + "\n".join(f"  {name}: {DESCRIPTIONS[name]}" for name in ALL_SCALES),
    )
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument(
        "--workers",
        type=int,
        default=min(2, os.cpu_count() or 1),
        help="local worker processes (default: %(default)s)",
    )
    r.add_argument(
        "--estimate",
        action="store_true",
        help="print the predicted time per job class and in total (cost model), run nothing",
    )
    r.add_argument(
        "--no-probe",
        action="store_true",
        help="with --estimate: skip the speed probe (about 1.5 s of MD) and give the times "
        "at the calibration machine's speed only",
    )
    r.add_argument(
        "--scheduler", default=None, help="Dask scheduler address (needs dask[distributed])"
    )
    r.add_argument(
        "--only",
        nargs="+",
        metavar="PREFIX",
        default=None,
        help="run only the scale's jobs under these key prefixes of whole segments\n"
        "(e.g. iii/C2 fig8; i/C1 is not i/C10), then draw the scale's figures that have data",
    )
    r.set_defaults(func=_cmd_reproduce)

    u = sub.add_parser("run", parents=[common], help="one protocol, one configuration")
    u.add_argument("protocol", nargs="?", help=", ".join(PROTOCOL_KINDS))
    u.add_argument("--scene", help="a TOML file with protocol = ... and its parameters")
    u.add_argument("--cells", type=int)
    u.add_argument("--n", type=int)
    u.add_argument("--label")
    u.add_argument("--fraction", type=float)
    u.add_argument("--phi", type=float)
    u.add_argument("--seed", type=int)
    u.add_argument(
        "--method",
        choices=METHODS,
        help="relaxation (each protocol accepts its own subset; default: the protocol's)",
    )
    u.add_argument("--store", help="HDF5 store to add the result to (checked before the run)")
    u.add_argument("--key", help="store key (default derived from the parameters)")
    u.set_defaults(func=_cmd_run)

    f = sub.add_parser(
        "figures",
        parents=[common],
        help="redraw the figures a store has data for, without recomputing (exit 1 if none)",
    )
    f.add_argument("store")
    f.add_argument("--out", default=None)
    f.set_defaults(func=_cmd_figures)

    s = sub.add_parser("show", parents=[common], help="list what a store holds")
    s.add_argument("store")
    s.set_defaults(func=_cmd_show)

    v = sub.add_parser(
        "view", parents=[common], help="draw a stored packing's force network to a PNG"
    )
    v.add_argument("store")
    v.add_argument("key", help="a configuration key, as `forcehet show` lists them")
    v.add_argument("--out", default=None, help="image path (default KEY.png)")
    v.add_argument("--view", default="slab", choices=["slab", "3d"])
    v.set_defaults(func=_cmd_view)

    c = sub.add_parser(
        "verify", parents=[common], help="check every record's checksums (exit 1 if damaged)"
    )
    c.add_argument("store")
    c.set_defaults(func=_cmd_verify)

    k = sub.add_parser(
        "pack", parents=[common], help="one self-contained file of a store, for sharing"
    )
    k.add_argument("store")
    k.add_argument("dest")
    k.set_defaults(func=_cmd_pack)

    w = sub.add_parser(
        "validate",
        parents=[common],
        help="the study's claims against a store (or several, read as one), as Markdown",
    )
    w.add_argument(
        "store",
        nargs="+",
        help="stores; each group of records (i, ii, iii, fig8, ...) from the first that has it",
    )
    w.add_argument("--out", default=None, help="report path (default: the first STORE's folder)")
    w.set_defaults(func=_cmd_validate)

    d = sub.add_parser(
        "demo", parents=[common], help="an fcc crystal with vacancies, minimised, summarised"
    )
    d.add_argument("--cells", type=int, default=6)
    d.add_argument("--fraction", type=float, default=0.03)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--method", default="fire", choices=["fire", "cg"])
    d.set_defaults(func=_cmd_demo)
    return ap


def _stdout_gone() -> int:
    # The reader of our stdout has gone (`forcehet show ... | head`): point stdout at
    # /dev/null so that the interpreter's final flush does not fail again, and end quietly
    # with the status of a process killed by SIGPIPE.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    return 128 + signal.SIGPIPE


def main(argv=None) -> int:
    from forcehet.study.reproduce import Interrupted
    from forcehet.study.sweep import Terminated, raise_on_sigterm

    args = build_parser().parse_args(argv)
    level = logging.DEBUG if args.verbose else logging.WARNING if args.quiet else logging.INFO
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        with raise_on_sigterm():
            status = args.func(args)
            sys.stdout.flush()  # a closed pipe shows here, not at exit
        return status
    except BrokenPipeError:
        return _stdout_gone()
    except Interrupted as stop:
        print(f"forcehet: {stop}", file=sys.stderr)
        return 128 + stop.signum
    except (KeyboardInterrupt, Terminated) as stop:
        signum = getattr(stop, "signum", signal.SIGINT)
        print(f"forcehet: interrupted by {signal.Signals(signum).name}", file=sys.stderr)
        return 128 + signum
    except (ValueError, OSError) as err:
        print(f"forcehet: error: {' '.join(str(err).split())}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
