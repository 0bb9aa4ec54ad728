"""Plain-data reports of the dynamics (damped modes in ``sspm evaluate``, ``sspm simulate``).

No rendering library here: tables, JSON and files all show these same numbers.
"""

from __future__ import annotations

import math

import numpy as np

from ..config.schema import Config
from ..errors import ConfigError, InputError, InputRef
from ..config.resolve import design_from_config
from ..model.dynamics import DampedModeAnalysis, ModalResponse, damped_modes, modal_free_response
from ..model.modal import MODE_LABELS
from ..model.evaluate import Evaluation, evaluate

#: The simulated time grid: samples per period of the fastest mode, and bounds on the sample count.
SAMPLES_PER_FASTEST_PERIOD = 60
#: The cap allows several decay times 1 / (zeta omega) of lightly damped modes (a damping ratio of
#: 2.5e-4 at 7.9 Hz decays by e in 80 s: 290,000 samples with a 60 Hz mode beside it).
MIN_SAMPLES, MAX_SAMPLES = 2001, 1_000_001
#: Default duration, in periods of the excited mode (the slowest design's when comparing).
DEFAULT_PERIODS = 20


def damped_mode_rows(analysis: DampedModeAnalysis, index: int = 0) -> list[dict]:
    """Per mode (the paper's order): the exact damped root, natural frequency, damping ratio and MPC,
    beside the proportional approximation from ``diag(D)`` and its relative eigenvalue error."""
    exact = analysis.exact
    values = {
        "s": exact.eigenvalues[index], "f": exact.frequency_hz[index], "zeta": exact.damping_ratio[index],
        "mpc": exact.mpc[index], "s_prop": analysis.proportional[index],
        "f_prop": analysis.omega[index] / (2.0 * np.pi), "zeta_prop": analysis.proportional_damping_ratio[index],
        "error": analysis.eigenvalue_error[index],
    }
    rows = []
    for i, label in enumerate(MODE_LABELS):
        rows.append({
            "label": label,
            "eigenvalue_re": float(values["s"][i].real),
            "eigenvalue_im": float(values["s"][i].imag),
            "frequency_hz": float(values["f"][i]),
            "damping_ratio": float(values["zeta"][i]),
            "mpc": float(values["mpc"][i]),
            "proportional_eigenvalue_re": float(values["s_prop"][i].real),
            "proportional_eigenvalue_im": float(values["s_prop"][i].imag),
            "proportional_frequency_hz": float(values["f_prop"][i]),
            "proportional_damping_ratio": float(values["zeta_prop"][i]),
            "eigenvalue_error": float(values["error"][i]),
        })
    return rows


def dynamics_keys(evaluation: Evaluation, leg_stiffness: float | None, index: int = 0) -> dict:
    """The ``damped_modes`` (None without a leg stiffness) and ``commutator`` keys of ``sspm evaluate``.

    The commutator does not depend on ``k`` (it is homogeneous of degree 0 in ``K``), so it is
    computed with ``k = 1`` when none is given.
    """
    analysis = damped_modes(evaluation, leg_stiffness or 1.0)
    return {
        "damped_modes": damped_mode_rows(analysis, index) if leg_stiffness else None,
        "commutator": float(analysis.commutator[index]),
    }


def response_report(name: str, evaluation: Evaluation, leg_stiffness: float, response: ModalResponse,
                    index: int = 0) -> dict:
    """One design's free response: excited mode, cross-talk ratio, per-mode peaks and theta."""
    peaks = response.peaks[index]
    return {
        "name": name,
        "theta_deg": float(np.degrees(evaluation.theta[index])),
        "leg_stiffness": leg_stiffness,
        "excited_mode": MODE_LABELS[response.mode],
        "cross_talk": float(response.cross_talk[index]),
        "peaks": {label: float(peaks[i]) for i, label in enumerate(MODE_LABELS)},
        "frequency_hz": {label: float(f) for label, f in
                         zip(MODE_LABELS, np.sqrt(leg_stiffness * evaluation.eigenvalues[index]) / (2 * np.pi))},
    }


def require_leg_stiffness(config: Config, command: str, overrides: str = "overrides") -> float:
    """The config's ``legs.stiffness``, or an :class:`~sspm_cli.config.load.InputError` saying how to give
    it (``overrides``: the parameter that holds that config's overrides, ``compare_overrides`` for
    simulate's second design)."""
    if config.legs.stiffness is None:
        raise InputError(None, (f"{config.display_name}: legs.stiffness is not set; sspm {command} needs the axial "
                                "leg stiffness k in N/m: add 'legs: {stiffness: 2.0e6}' to the config or pass ",
                                InputRef(overrides, "the override"), " legs.stiffness=2e6"))
    return float(config.legs.stiffness)


def parse_mode(text: str) -> int:
    """The excited mode: 1..6 in the paper's order or a mode label; returns the column 0..5."""
    value = str(text).strip()
    if value.isdigit() and 1 <= int(value) <= len(MODE_LABELS):
        return int(value) - 1
    labels = {label.replace(" ", "").lower(): i for i, label in enumerate(MODE_LABELS)}
    key = value.replace(" ", "").replace("_", "").lower()
    if key in labels:
        return labels[key]
    raise InputError("mode", "give a mode number 1..6 or its label "
                     f"({', '.join(f'{i + 1} {label}' for i, label in enumerate(MODE_LABELS))})", value=str(text))


def time_grid(frequencies_hz, excited: int, duration: float | None):
    """Uniform times from 0 to ``duration`` (default: DEFAULT_PERIODS periods of the excited mode of
    the slowest design) with SAMPLES_PER_FASTEST_PERIOD samples per period of the fastest mode."""
    frequencies_hz = np.asarray(frequencies_hz, dtype=float)
    if duration is None:
        duration = DEFAULT_PERIODS / float(frequencies_hz[:, excited].min())
    elif not (math.isfinite(duration) and duration > 0):
        raise InputError("duration", "give a simulated time in seconds > 0", value=str(duration))
    samples = math.ceil(duration * float(frequencies_hz.max()) * SAMPLES_PER_FASTEST_PERIOD) + 1
    if samples > MAX_SAMPLES:
        longest = (MAX_SAMPLES - 1) / (float(frequencies_hz.max()) * SAMPLES_PER_FASTEST_PERIOD)
        raise InputError("duration", f"needs {samples} samples to resolve the fastest mode "
                                     f"({float(frequencies_hz.max()):.4g} Hz); give at most {longest:.4g} s",
                         value=f"{duration:g}")
    return np.linspace(0.0, duration, max(samples, MIN_SAMPLES))


def simulate_configs(configs: list[Config], mode: int, duration: float | None):
    """Free response of each config's design from ``q_mode(0) = 1``, on one common time grid.

    Returns the report (``designs``: one :func:`response_report` each), the times and the responses.
    """
    stiffness = [require_leg_stiffness(config, "simulate", "compare_overrides" if k else "overrides")
                 for k, config in enumerate(configs)]
    evaluations = [evaluate(design_from_config(config)) for config in configs]
    for config, evaluation in zip(configs, evaluations):
        if not evaluation.valid[0]:
            raise ConfigError(f"{config.display_name}: the design has no valid modes (no geometry or a singular K)")
    frequencies = np.concatenate([np.sqrt(k * e.eigenvalues) / (2 * np.pi) for k, e in zip(stiffness, evaluations)])
    times = time_grid(frequencies, mode, duration)
    responses = [modal_free_response(e, k, mode, times) for k, e in zip(stiffness, evaluations)]
    designs = [response_report(config.display_name, e, k, r)
               for config, e, k, r in zip(configs, evaluations, stiffness, responses)]
    report = {
        "excited_mode": MODE_LABELS[mode],
        "mode": mode + 1,
        "initial_condition": f"q[{MODE_LABELS[mode]}](0) = 1, every other modal coordinate and every velocity 0",
        "normalization": "stiffness",
        "duration_s": float(times[-1]),
        "samples": int(times.size),
        "time_step_s": float(times[1] - times[0]),
        "designs": designs,
        "cross_talk": designs[0]["cross_talk"],
    }
    if len(designs) > 1:
        first, other = designs[0]["cross_talk"], designs[1]["cross_talk"]
        report["cross_talk_ratio_compare_over_config"] = other / first if first > 0 else None
    return report, times, responses


def response_csv(times, names: list[str], responses: list[ModalResponse]) -> str:
    """The modal coordinates against time as CSV: ``time_s`` then one column per design and mode."""
    header = ["time_s"] + [f"{name}: q {label}" for name in names for label in MODE_LABELS]
    columns = [np.asarray(times)[:, None]] + [r.q[0] for r in responses]
    body = np.concatenate(columns, axis=1)
    lines = [",".join(f'"{h}"' if "," in h else h for h in header)]
    lines += [",".join(f"{value:.12g}" for value in row) for row in body]
    return "\n".join(lines) + "\n"
