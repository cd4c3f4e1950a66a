"""What every part of the paper pipeline shares: where the repository is, the log line, and
the number helpers (nan, finite, mean_sem)."""
from __future__ import annotations

import datetime
import math
import os
from typing import Tuple

import numpy as np


HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # python/
ROOT = os.path.dirname(HERE)
DPI = 120
PAPER = "Moon, Swift & Swinney, Phys. Rev. E 69, 031301 (2004)"


def log(msg: str) -> None:
    print(f"[paper {datetime.datetime.now().strftime('%H:%M:%S')}] {msg}", flush=True)


def nan() -> float:
    return float("nan")


def finite(x) -> bool:
    return x is not None and isinstance(x, (int, float)) and math.isfinite(x)


def mean_sem(x: np.ndarray) -> Tuple[float, float, float]:
    """mean, standard error of the mean, standard deviation (nan for empty input)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return nan(), nan(), nan()
    if len(x) == 1:
        return float(x[0]), nan(), nan()
    sd = float(np.std(x, ddof=1))
    return float(np.mean(x)), sd / math.sqrt(len(x)), sd
