"""What a benchmark runs: the curriculum, strategies, seeds, class orders and the teaching settings of every run.

Every run is a grid trial (`experiments.grid.spec.Trial`): its id hashes its parameters, so a rerun of the same
benchmark (or of a larger one) skips the runs already finished.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments.errors import ExperimentError
from experiments.grid.spec import Trial, _digest
from experiments.run.config import labels_rule
from vae.config import STRATEGIES
from validation import Rule, Validated, checked, integer, optional

MAX_ORDERS = 100  # class orders per benchmark, far above any useful number


def _names(options: tuple[str, ...]) -> Rule:
    return Rule(lambda v: isinstance(v, tuple | list) and len(v) > 0 and len(set(v)) == len(v)
                and all(x in options for x in v), f"must be distinct names of {options}", tuple)


def _seeds(value: Any) -> bool:
    return (isinstance(value, tuple | list) and len(value) > 0 and len(set(value)) == len(value)
            and all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**32 for s in value))


@dataclass(frozen=True)
class BenchmarkPlan(Validated):
    """Every setting of a benchmark; stored in benchmark.json."""

    error = ExperimentError

    # The curriculum in its given order (order 0); the other orders are seeded permutations of it.
    classes: tuple[str, ...] = checked(("wave", "dance", "fly"), labels_rule())
    # The strategies compared, the paper's and the baselines (`vae.config.STRATEGIES`).
    strategies: tuple[str, ...] = checked(("replay-continuous", "exemplar-replay", "joint", "naive"),
                                          _names(STRATEGIES))
    # Seeds of the runs (demonstrations, learner and judge of each run).
    seeds: tuple[int, ...] = checked((0,), Rule(_seeds, "must be distinct integers in [0, 2**32)", tuple))
    # Class orders: the given one and orders - 1 distinct seeded permutations of it.
    orders: int = checked(2, integer(1, MAX_ORDERS))
    # Seed of the permutations.
    order_seed: int = checked(0, integer(0, 2**32 - 1))
    # A recorded motion file or ICDL folder with a split instead of the synthetic demonstrator.
    data: str | None = checked(None, optional(Rule(lambda v: isinstance(v, str) and v != "", "must be a path")))
    # Synthetic only: a folder of the user's class specs, added to the shipped ones (as `teach --specs`).
    specs: str | None = checked(None, optional(Rule(lambda v: isinstance(v, str) and v != "", "must be a path")))
    # Teaching settings of every run (`experiments.run.config.RunConfig`'s fields; the others keep its defaults).
    max_demos: int = checked(20, integer(1))
    consecutive: int = checked(2, integer(1))
    n_samples: int = checked(100, integer(2))
    n_executed: int = checked(10, integer(0))
    reference_demos: int = checked(20, integer(2))
    heldout_demos: int = checked(10, integer(1))
    # exemplar-replay's memory: demonstrations stored per class (None: `vae.config.StrategyConfig`'s default).
    exemplars_per_class: int | None = checked(None, optional(integer(1, 10_000)))

    def check(self) -> None:
        self.require(self.data is None or self.specs is None, "specs",
                     "class specs are for the synthetic demonstrator; recorded data (data) brings its own classes")
        possible = math.factorial(len(self.classes))
        self.require(self.orders <= possible, "orders", f"exceeds the {possible} orders of {len(self.classes)} classes")

    def class_orders(self) -> list[tuple[str, ...]]:
        """The given order, then distinct permutations drawn with ``order_seed``."""
        import numpy as np

        rng = np.random.default_rng(self.order_seed)
        orders = [tuple(self.classes)]
        while len(orders) < self.orders:
            order = tuple(self.classes[i] for i in rng.permutation(len(self.classes)))
            if order not in orders:
                orders.append(order)
        return orders

    def run_settings(self) -> dict[str, Any]:
        """The RunConfig fields every run shares; with ``specs``, also the digests of the user's specs the
        curriculum uses, so that an edited spec is a new run (without, the ids of earlier benchmarks stay)."""
        learner = {} if self.exemplars_per_class is None else {"replay": {
            "exemplars_per_class": self.exemplars_per_class}}
        shared = {"max_demos": self.max_demos, "consecutive": self.consecutive, "n_samples": self.n_samples,
                  "n_executed": self.n_executed, "reference_demos": self.reference_demos,
                  "heldout_demos": self.heldout_demos, "data": self.data, "learner": learner}
        if self.specs is not None:
            from pepper_sim.demonstrator.spec import load_specs

            shipped, mine = load_specs(), load_specs(self.specs)
            shared.update(specs=self.specs, spec_digests={c: mine[c].digest() for c in self.classes
                                                          if c in mine and c not in shipped})
        return shared

    def trials(self) -> list[Trial]:
        """One trial per strategy x seed x order."""
        shared = self.run_settings()
        out = []
        for strategy, seed, (k, order) in itertools.product(self.strategies, self.seeds,
                                                             enumerate(self.class_orders())):
            params = {"strategy": strategy, "seed": seed, "order": k, "classes": list(order), **shared}
            out.append(Trial(_digest(params), params))
        return out

    def to_dict(self) -> dict[str, Any]:
        return {**super().to_dict(), "classes": list(self.classes), "strategies": list(self.strategies),
                "seeds": list(self.seeds)}


def shipped_classes(specs: str | Path | None = None) -> tuple[str, ...]:
    """Every class of the shipped spec library (`pepper_sim/specs/*.yaml`), in file-name order, then those of the
    user's spec folder ``specs`` when given."""
    from pepper_sim.demonstrator.spec import load_specs

    return tuple(load_specs(specs))


def data_classes(path: str | Path) -> tuple[str, ...]:
    """The classes of a recorded motion file or ICDL folder, in their order there."""
    from experiments.run.sources import load_dataset

    return tuple(load_dataset(path).classes)
