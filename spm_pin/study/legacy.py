"""The checkpoint of spm_pin 0.1.0: ``checkpoint.pkl``, a pickle of the :class:`StudyState`, read only when
trusted (``--trust-pickle``: unpickling a file can run any code). Studies resumed from it write the current
format (:mod:`spm_pin.study.checkpoint`).
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np

from ..errors import SpmError
from ..evaluate import CONSTRAINT_NAMES
from .archive import rebuild_archive
from .state import StudyState

__all__ = ["LEGACY_CHECKPOINT_NAME", "load_legacy_checkpoint"]

#: the checkpoint of spm_pin 0.1.0: a pickle, loaded only with ``trust_pickle`` (``--trust-pickle``)
LEGACY_CHECKPOINT_NAME = "checkpoint.pkl"

_LEGACY_VERSION = 1


def _legacy_message(path: Path) -> str:
    return (
        f"{path} is a pickle from spm_pin 0.1.0: loading it could run code; rerun the study, or pass "
        "--trust-pickle to `spm-pin study resume` to load it anyway"
    )


def _load_pickle(path: Path) -> StudyState:
    try:
        with path.open("rb") as fh:
            payload = pickle.load(fh)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError, ValueError) as err:
        raise SpmError(f"{path}: cannot read the checkpoint: {err}") from None
    if not isinstance(payload, dict) or payload.get("version") != _LEGACY_VERSION:
        raise SpmError(f"{path}: checkpoint of an unknown version")
    state = payload.get("state")
    if not isinstance(state, StudyState):
        raise SpmError(f"{path}: not a study checkpoint")
    return state


def load_legacy_checkpoint(path: Path, trust_pickle: bool = False) -> StudyState:
    """The state in spm_pin 0.1.0's checkpoint ``path`` (raises :class:`SpmError`, one line, if it cannot be
    read); unpickled only if ``trust_pickle``, otherwise the error says how to go on."""
    path = Path(path)
    if not trust_pickle:
        raise SpmError(_legacy_message(path))
    return _with_archive(_with_current_columns(_load_pickle(path)))


def _with_current_columns(state: StudyState) -> StudyState:
    """0.1.0's history has a column per constraint g1-g7; today's has g8 too (NaN: not computed), before the
    ``feasible`` column."""
    h = np.asarray(state.history, dtype=float)
    n_old = len(CONSTRAINT_NAMES) - 1
    if h.ndim == 2 and h.shape[1] - (2 + 2 + n_old + 1) in (5, 6):
        state.history = np.insert(h, h.shape[1] - 1, np.nan, axis=1)
    return state


def _with_archive(state: StudyState) -> StudyState:
    """0.1.0 kept no archive and its ``hv`` was the population's: both rebuilt from the history."""
    from ..config.study import StudyConfig

    state.hv_population = list(state.hv)
    reference = StudyConfig.from_config(state.config_raw).hv_reference
    state.archive, state.hv = rebuild_archive(np.asarray(state.history, dtype=float), reference)
    return state
