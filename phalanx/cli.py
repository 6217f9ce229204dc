"""The ``phalanx`` command: ``train``, ``evaluate``, ``report`` and ``archive``.

::

    phalanx train [overrides]                 Hydra: -m for multirun, hydra.run.dir=... honoured
    phalanx train resume=<run_dir> [key=value]   continue a run from its checkpoint
    phalanx evaluate <run_dir> [env.*=... episodes=N opponent=random|scripted|self|<run_dir>]
    phalanx report <run_or_multirun_dir> [--markdown]   --markdown: page by <dir>/sections.yaml
    phalanx archive <run_or_multirun_dir> <dest>   keep what report reads, no checkpoints

Bad input (unknown key, wrong type, impossible size, missing run directory or package) stops
with one line ``phalanx <command>: error: ...`` on stderr and exit code 2; a write that fails
during a run (a full disk) with one such line and exit code 1, the last checkpoint kept.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

USAGE = __doc__.split("::", 1)[1].split("Bad input", 1)[0].strip("\n")
EXIT_USAGE = 2
#: exit status of a run stopped by a fault of the machine (a write that failed: a full disk)
EXIT_FAULT = 1


class UsageError(ValueError):
    """A command line that cannot run; its message is printed as one line."""


def stop(program: str, message: str) -> NoReturn:
    """End ``program`` on bad input: one line ``<program>: error: <message>`` on stderr and
    exit code :data:`EXIT_USAGE` (the commands here and the scripts of ``bench/`` alike)."""
    print(f"{program}: error: {message}", file=sys.stderr)
    raise SystemExit(EXIT_USAGE)


def _hydra_hints(text: str) -> str:
    """Shorter Hydra messages: no search path listing, no schema names, a hint for typos."""
    text = text.split("Config search path:", 1)[0]
    text = " ".join(word for word in text.split(" ") if not word.endswith("_config"))
    if text.startswith("Could not override"):
        text = text.rstrip(".") + " (no such key: check its spelling in `phalanx train --cfg job`)"
    return text


def one_line(error: BaseException) -> str:
    """A single sentence for ``error`` (Hydra/OmegaConf errors carry the detail in their cause)."""
    parts = [str(error).strip()]
    cause = error.__cause__ or (None if error.__suppress_context__ else error.__context__)
    if cause is not None and str(cause).strip() and str(cause).strip() not in parts[0]:
        parts.append(str(cause).strip())
    text = ": ".join(parts)
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    lines = [line for line in lines if not line.startswith(("full_key:", "object_type", "Set the"))]
    lines = [line for line in lines if not line.startswith("To append to your config")]
    return _hydra_hints(" ".join(lines)).strip().rstrip(".") + "."


def fault_line(error: OSError) -> str:
    """One sentence for a write that failed (a full disk): the file and the reason, and, when
    it stopped a run (``phalanx.train.run_loop`` puts its ``run_dir`` on the error), how to go
    on from what the run kept (the last ``checkpoint.pt`` is written atomically, so whole)."""
    where = f" {error.filename}" if error.filename else ""
    line = f"could not write{where} ({(error.strerror or str(error)).rstrip('.').lower()})"
    run_dir = getattr(error, "run_dir", None)
    if run_dir is None:
        return line + "."
    return (
        f"{line}; the run's finished iterations up to its last checkpoint are kept: make "
        f"room, then phalanx train resume={run_dir}"
    )


def usage_errors() -> tuple[type[BaseException], ...]:
    """The errors that mean bad input (a config key, a value, a missing file or package), each
    reported by :func:`one_line` and :func:`stop`, never with a traceback."""
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    return (ValueError, ImportError, HydraException, OmegaConfBaseException, FileNotFoundError)


def _split_resume(argv: Sequence[str]) -> tuple[str | None, list[str]]:
    resume, rest = None, []
    for arg in argv:
        if arg.startswith("resume="):
            resume = arg.split("=", 1)[1]
        else:
            rest.append(arg)
    return resume, rest


def _config_overrides(argv: Sequence[str]) -> list[list[str]]:
    """Override lists to check before Hydra runs: one per value of each sweep (``-m``)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    plain = [arg for arg in argv if not arg.startswith("-")]
    parsed = OverridesParser.create().parse_overrides(plain)
    sweeps = [o for o in parsed if o.is_sweep_override()]
    base = [o.input_line for o in parsed if not o.is_sweep_override()]
    firsts = {o.get_key_element(): next(iter(o.sweep_string_iterator())) for o in sweeps}
    checks = [base + [f"{key}={value}" for key, value in firsts.items()]]
    for override in sweeps:
        key = override.get_key_element()
        others = [f"{k}={v}" for k, v in firsts.items() if k != key]
        checks += [base + others + [f"{key}={v}"] for v in override.sweep_string_iterator()]
    return checks


#: Hydra flags besides -m/--multirun: with any of them Hydra prints or inspects; no pre-check.
HYDRA_INFO_FLAGS = ("-c", "--cfg", "-p", "--package", "-i", "--info", "-h", "--help")
HYDRA_INFO_FLAGS += ("--hydra-help", "-cn", "--config-name", "-cp", "--config-path")
HYDRA_INFO_FLAGS += ("-cd", "--config-dir", "--shell-completion", "-sc", "--version")


def check_overrides(argv: Sequence[str]) -> None:
    """Compose and validate the config for ``argv`` and build its envs once (one sub-env), so
    impossible sizes (and learner options the env cannot serve, ``check_env``) stop here with
    one sentence; raises the first error found."""
    from omegaconf import OmegaConf

    from phalanx.config import compose, eval_env_config, validate

    for overrides in _config_overrides(argv):
        cfg = compose(overrides)
        OmegaConf.resolve(cfg)
        validate(cfg)
        check_env = getattr(OmegaConf.to_object(cfg.algo), "check_env", None)
        for env_cfg in (OmegaConf.to_object(cfg.env), eval_env_config(cfg)):
            env = env_cfg.build(num_envs=1, device="cpu", seed=0)
            if check_env is not None:
                check_env(env)
            env.close()


def _job_config(argv: list[str]) -> list[str] | None:
    """The overrides of ``phalanx train --cfg job [overrides]`` (also ``-c job``), else None."""
    for index, arg in enumerate(argv[:-1]):
        if arg in ("-c", "--cfg") and argv[index + 1] == "job":
            rest = argv[:index] + argv[index + 2 :]
            if not any(a in ("-m", "--multirun") or a.startswith("-") for a in rest):
                return rest
    return None


def print_job_config(overrides: list[str]) -> None:
    """The composed config, each non-default value followed by ``# <where it came from>``."""
    from phalanx.algorithms import ALGOS
    from phalanx.config import annotated_yaml, compose_with_sources, schema_name, to_saved
    from phalanx.envs.configs import ENVS

    cfg, sources = compose_with_sources(overrides)
    names = {"env_name": schema_name(cfg.env, ENVS), "algo_name": schema_name(cfg.algo, ALGOS)}
    print(annotated_yaml(to_saved(cfg, **names), sources), end="")


def _train(argv: list[str]) -> int:
    resume, rest = _split_resume(argv)
    if resume is not None:
        from phalanx.train import resume as resume_run

        resume_run(resume, rest)
        return 0
    job = _job_config(rest)
    if job is not None:
        print_job_config(job)
        return 0
    from phalanx.config import hydra_overrides

    rest = hydra_overrides(rest)
    if not any(arg.split("=", 1)[0] in HYDRA_INFO_FLAGS for arg in rest):
        check_overrides(rest)
    _hydra_train(rest)
    return 0


#: what Hydra writes into a run directory before the run starts.
HYDRA_FILES = {".hydra", "cli.log", "train.log", "multirun.yaml"}


def discard_unstarted(run_dir: Path) -> None:
    """Remove ``run_dir`` when it holds only Hydra's own files: a run that failed in its set-up
    leaves no directory behind (one holding anything of a run is kept)."""
    if run_dir.is_dir() and {path.name for path in run_dir.iterdir()} <= HYDRA_FILES:
        shutil.rmtree(run_dir, ignore_errors=True)


def _hydra_train(argv: list[str]) -> None:
    """Run ``phalanx.train.train`` under ``hydra.main`` with ``argv`` as the command line."""
    import hydra
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from phalanx.config import finalize, register_configs
    from phalanx.train import train

    register_configs()

    @hydra.main(config_path="pkg://phalanx.configs", config_name="config", version_base="1.3")
    def task(cfg) -> None:
        run_dir = Path(HydraConfig.get().runtime.output_dir)
        try:
            cfg, sources = finalize(cfg, HydraConfig.get().overrides.task)
            if HydraConfig.get().mode == RunMode.MULTIRUN and cfg.logger.group is None:
                cfg.logger.group = HydraConfig.get().sweep.dir
            train(cfg, run_dir, sources=sources)
        except usage_errors() as error:
            discard_unstarted(run_dir)
            stop("phalanx train", one_line(error))
        except OSError as error:
            print(f"phalanx train: error: {fault_line(error)}", file=sys.stderr)
            sys.exit(EXIT_FAULT)

    saved_argv = sys.argv
    sys.argv = ["phalanx-train", *argv]
    try:
        task()
    finally:
        sys.argv = saved_argv


def _evaluate(argv: list[str]) -> int:
    if not argv or argv[0].startswith("-") or "=" in argv[0]:
        raise UsageError("phalanx evaluate needs a run directory first: phalanx evaluate <run_dir>")
    from phalanx.evaluation import evaluate_run

    fields = evaluate_run(argv[0], argv[1:])
    print(json.dumps(fields))
    return 0


def _report(argv: list[str]) -> int:
    markdown = "--markdown" in argv
    argv = [arg for arg in argv if arg != "--markdown"]
    if len(argv) != 1 or argv[0].startswith("-"):
        raise UsageError(
            "phalanx report needs exactly one directory: phalanx report <dir> [--markdown]"
        )
    if markdown:
        from phalanx.report import results_page

        print(results_page(argv[0]), end="")
        return 0
    from phalanx.report import report

    print(report(argv[0]).table)
    return 0


def _archive(argv: list[str]) -> int:
    if len(argv) != 2:
        raise UsageError(
            "phalanx archive needs a run or multirun directory and a destination: "
            "phalanx archive <dir> <dest>"
        )
    from phalanx.report import archive_runs

    runs = archive_runs(argv[0], argv[1])
    print(json.dumps({"runs": len(runs), "dest": argv[1]}))
    return 0


COMMANDS: dict[str, Callable[[list[str]], int]] = {
    "train": _train,
    "evaluate": _evaluate,
    "report": _report,
    "archive": _archive,
}


def prefer_passive_threads() -> None:
    """Let torch's idle OpenMP threads sleep instead of spinning (``OMP_WAIT_POLICY=PASSIVE``)
    unless the environment says otherwise; only before torch is loaded, when it still counts.
    Spinning threads fight a shared machine's other processes for the cores; the cost of
    sleeping ones on an idle machine is small (``bench/threads.py``, docs/benchmarks.md)."""
    if "torch" not in sys.modules:
        os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``phalanx`` console script and of ``python -m phalanx``."""
    prefer_passive_threads()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(f"usage:\n{USAGE}")
        return 0 if argv else EXIT_USAGE
    command, rest = argv[0], argv[1:]
    if command not in COMMANDS:
        print(
            f"phalanx: error: unknown command {command!r}; use one of {sorted(COMMANDS)}.",
            file=sys.stderr,
        )
        return EXIT_USAGE
    try:
        return COMMANDS[command](rest)
    except usage_errors() as error:
        print(f"phalanx {command}: error: {one_line(error)}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as error:  # a write that failed (a full disk)
        print(f"phalanx {command}: error: {fault_line(error)}", file=sys.stderr)
        return EXIT_FAULT
