"""An experiment's plan: everything fixed for the whole experiment, built once, before any run.

A transfer experiment's plan (:class:`TransferPlan`) holds its arms'
observers, the mapping from source to target, the symmetries, the seeds and
a source shared by every run; a team experiment's (:class:`TeamPlan`) its
members' observers, learners and seeds. Either computes runs ``a..b-1``
(``batch``) and names the arrays of a run file (``expected``); the one runner
(:mod:`semiotics.learning.experiments.run`) does the rest for both kinds.

A team experiment puts every member (``agent AGENT with LEARNER x COUNT``,
expanded in the order written) in one world per run and trains them together
(:func:`~semiotics.learning.train.train_team`), sharing experience every
``share every N`` steps when set. The curves are per agent: member k of sign
``typeB`` is the arm ``typeb_k`` (k counts that sign's members from 0, as the
PettingZoo names do), so the arms of two experiments with the same members
line up in ``semiotics plot DIR1 DIR2 -o OUT.png``. Run ``i`` of a team
experiment of seed ``S`` uses the ``i``-th child of
``numpy.random.SeedSequence(S)``, whichever batch, process or resume computes
it; its ``metrics.json`` gives per arm the jumpstart, asymptote, total food and
time to threshold (90% of the best arm's mean asymptote).

For run ``i`` of a transfer experiment with seed ``S``:

- the source (per-run sources) uses ``phase_seed(S, 0)``'s i-th child;
  a shared source is run 0 of that phase, an aggregate the first K runs;
- the target and the baseline both use ``phase_seed(S, 1)``'s i-th child: the
  same world, the same initial table; the target's table is that initial
  table with the transferred values written over every entry the source
  experienced;
- extra arms (``compare``) use ``phase_seed(S, 2 + j)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from semiotics.errors import DataError
from semiotics.learning.budget import check_footprint, observer_of
from semiotics.learning.experience import rules_transfer
from semiotics.learning.metrics import arm_metrics
from semiotics.learning.planning import learner_model
from semiotics.learning.tables import load_table
from semiotics.learning.train import Budget, Result, initial_tables, train, train_team
from semiotics.learning.transfer import aggregate, symmetrize, transfer
from semiotics.learning.transitions import Transitions, run_rows
from semiotics.learning.validation import mapping_options, team_observers
from semiotics.model.specs import ExperimentSpec, TeamSpec
from semiotics.network.mapping import build_mapping
from semiotics.network.symmetry import symmetry_images
from semiotics.worlds.rng import phase_seed, run_seeds
from semiotics.worlds.sensing import Observer

if TYPE_CHECKING:
    from semiotics.logic.inference import Interpretation
    from semiotics.model import Model

__all__ = ["TransferPlan", "TeamPlan", "make_plan", "arm_names", "member_names", "team_metrics", "team_title"]


def member_names(agents: list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """``typea_0, typea_1, typeb_0, ...``: each member's sign, lower case, and its index among that sign's members.

    Examples
    --------
    >>> member_names(["typeA", "typeB", "typeA"])
    ('typea_0', 'typeb_0', 'typea_1')
    """
    seen: dict[str, int] = {}
    out = []
    for agent in agents:
        k = seen.get(agent, 0)
        seen[agent] = k + 1
        out.append(f"{agent.lower()}_{k}")
    return tuple(out)


class TeamPlan:
    """Everything fixed for a whole team experiment: the members' observers and learners, the runs' seeds.

    The interface the runner uses (as for a transfer experiment's plan):
    :meth:`batch` computes runs ``a..b-1``, :meth:`expected` names the arrays
    of a run file, :meth:`finish` turns the runs into curves and metrics.
    """

    def __init__(self, model: Model, spec: TeamSpec, jobs: int, interpretation: Interpretation) -> None:
        self.model, self.spec, self.jobs, self.interpretation = model, spec, jobs, interpretation
        self.pool: Any = None  # a process pool: batches split across it (train_team runs in one process)
        # (run_range, model, name, settings): what a worker calls for a slice of runs (set by the runner).
        self.task: tuple[Any, ...] | None = None
        self.on_steps: Callable[[int], None] | None = None
        self.observers = team_observers(interpretation, spec)
        self.learners = [model.learner(learner) for _, learner in spec.members()]
        self.arms = member_names([agent for agent, _ in spec.members()])
        self.seeds = run_seeds(spec.seed, spec.runs)

    def expected(self, save_tables: bool, save_transitions: bool = False
                 ) -> dict[str, tuple[tuple[int, ...], np.dtype[Any]]]:
        """The arrays of a run file, their shapes (-1: any length) and dtypes."""
        floats, integers = np.dtype(np.float64), np.dtype(np.int64)
        shapes: dict[str, tuple[tuple[int, ...], np.dtype[Any]]] = {}
        for arm, observer in zip(self.arms, self.observers, strict=True):
            shapes[f"curve_{arm}"] = ((-(-self.spec.steps // self.spec.episode),), floats)
            if save_tables:
                table = (*observer.shape, len(observer.actions))
                shapes[f"q_{arm}"], shapes[f"counts_{arm}"] = (table, floats), (table, integers)
            if save_transitions:
                shapes[f"transitions_{arm}"] = ((-1, 5), integers)
        return shapes

    def batch(self, a: int, b: int, keep_tables: bool, keep_transitions: bool = False) -> list[dict[str, np.ndarray]]:
        """Runs ``a..b-1``: in this process, or split across the pool's workers."""
        if self.pool is not None and self.task is not None and b - a > 1:
            run_range, model, name, settings = self.task
            bounds = np.linspace(a, b, min(self.jobs, b - a) + 1).astype(int)
            futures = [self.pool.submit(run_range, model, name, int(lo), int(hi), save_tables=keep_tables,
                                        save_transitions=keep_transitions, **settings)
                       for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]
            done: list[dict[str, np.ndarray]] = []
            for future, lo, hi in zip(futures, bounds[:-1], bounds[1:], strict=True):
                done.extend(future.result())
                if self.on_steps is not None:
                    self.on_steps(int(hi - lo) * self.spec.steps)
            return done
        spec = self.spec
        result = train_team(self.interpretation, self.observers, self.learners, Budget(spec.steps, b - a, spec.episode),
                            share_every=spec.share or None, seeds=self.seeds[a:b],
                            record_transitions=keep_transitions)
        out: list[dict[str, np.ndarray]] = []
        for i in range(b - a):
            data: dict[str, np.ndarray] = {}
            for k, arm in enumerate(self.arms):
                data[f"curve_{arm}"] = result.food[i, k].astype(np.float64)
                if keep_tables:
                    data[f"q_{arm}"] = np.ascontiguousarray(result.q[k][i], dtype=np.float64)
                    data[f"counts_{arm}"] = np.ascontiguousarray(result.counts[k][i], dtype=np.int64)
                if result.transitions is not None:
                    data[f"transitions_{arm}"] = run_rows(result.transitions[k], i)
            out.append(data)
        if self.on_steps is not None:
            self.on_steps((b - a) * spec.steps)
        return out

    def curves(self, done: dict[int, dict[str, np.ndarray]]) -> np.ndarray:
        """(arms, runs, episodes) food per episode."""
        return np.stack([np.stack([done[i][f"curve_{arm}"] for i in range(self.spec.runs)]) for arm in self.arms])

    def tables(self, done: dict[int, dict[str, np.ndarray]]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Each arm's final tables over the runs (when the run files hold them)."""
        return {arm: (np.stack([done[i][f"q_{arm}"] for i in range(self.spec.runs)]),
                      np.stack([done[i][f"counts_{arm}"] for i in range(self.spec.runs)]))
                for arm in self.arms if f"q_{arm}" in done[0]}

    def observer(self, arm: str) -> Observer:
        """The observer of an arm (a member)."""
        return self.observers[self.arms.index(arm)]


def team_metrics(arms: tuple[str, ...], curves: np.ndarray) -> dict[str, Any]:
    """Per arm: jumpstart, asymptote, total food, time to threshold (90% of the best arm's mean asymptote)."""
    tail = max(1, int(round(curves.shape[2] * 0.1)))
    best = max(float(c[:, -tail:].mean()) for c in curves)
    metrics: dict[str, Any] = {"threshold": 0.9 * best, "arms": {}}
    for arm, c in zip(arms, curves, strict=True):
        metrics["arms"][arm] = {k: v.as_dict() for k, v in arm_metrics(c, 0.9 * best).items()}
    return metrics


def team_title(spec: TeamSpec) -> str:
    """The plot title of a team experiment."""
    team = ", ".join(str(arm) for arm in spec.agents)
    sharing = f"share every {spec.share}" if spec.share else "no sharing"
    return (f"{spec.name}: {team}, {sharing}\n{spec.runs} runs x {spec.steps:,} steps, episode {spec.episode}, "
            f"seed {spec.seed}")


def arm_names(spec: ExperimentSpec | TeamSpec) -> tuple[str, ...]:
    """The arms of an experiment's curves: source (unless read from a file), target, baseline, compared arms;
    or a team's members."""
    if isinstance(spec, TeamSpec):
        return member_names([agent for agent, _ in spec.members()])
    extra = tuple(f"{arm.agent}_{arm.learner}" for arm in spec.compare)
    source = () if spec.source.table is not None else ("source",)
    return (*source, "target", "baseline", *extra)


class TransferPlan:
    """Everything fixed for a whole transfer experiment: observers (each built once), mapping, seeds, sources."""

    def __init__(self, model: Model, spec: ExperimentSpec, jobs: int, interpretation: Any,
                 batch: int | None = None) -> None:
        self.model, self.spec, self.jobs = model, spec, jobs
        self.interpretation = interpretation  # (a planning learner's sign model is built from it)
        self.pool: Any = None  # one process pool for every train() call of the experiment
        world = model.world(spec.world)
        self.world = world
        # One interpretation of the model serves every observer, the mapping and the symmetries.
        meaning = spec.meaning == "on"  # 'meaning off': the ablation, every action everywhere
        # Each agent's observer (and meaning) once per interpretation: the checks before built them already.
        self.source_obs = observer_of(interpretation, spec.source.agent, world, meaning=meaning)
        self.target_obs = observer_of(interpretation, spec.target.agent, world, meaning=meaning)
        self.compare_obs = [observer_of(interpretation, arm.agent, world, meaning=meaning) for arm in spec.compare]
        check_footprint(spec, self.source_obs, self.target_obs, self.compare_obs, jobs, batch)
        self.mapping = build_mapping(interpretation, spec.source.agent, spec.target.agent, **mapping_options(spec))
        self.images = [(i.axes, i.actions) for i in symmetry_images(interpretation, spec.source.agent, spec.symmetry)]
        self.source_seeds = run_seeds(phase_seed(spec.seed, 0), max(spec.runs, spec.aggregate))
        self.target_seeds = run_seeds(phase_seed(spec.seed, 1), spec.runs)
        self.compare_seeds = [run_seeds(phase_seed(spec.seed, 2 + j), spec.runs) for j in range(len(spec.compare))]
        self.target_init = model.learner(spec.target.learner)
        for arm in (spec.source, spec.target, *spec.compare):  # before any run: a model this block cannot build
            if model.learner(arm.learner).plans and model.learner(arm.learner).model == "from":
                learner_model(interpretation, model.learner(arm.learner), self.target_obs)  # (raises)
        self.shared: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # q, counts, curves
        self.source_transitions: Transitions | None = None  # a shared or aggregate source's, when recorded
        self.on_steps: Callable[[int], None] | None = None

    def expected(self, save_tables: bool, save_transitions: bool = False
                 ) -> dict[str, tuple[tuple[int, ...], np.dtype[Any]]]:
        """The arrays of a run file, their shapes (-1: any length) and dtypes."""
        per_run_source = self.spec.source.table is None and self.spec.sources == "per-run"
        shapes: dict[str, tuple[tuple[int, ...], np.dtype[Any]]] = {}
        observers = {"target": self.target_obs, "baseline": self.target_obs}
        observers.update({f"{arm.agent}_{arm.learner}": o for arm, o in zip(self.spec.compare, self.compare_obs, strict=True)})
        if per_run_source:
            observers = {"source": self.source_obs, **observers}
        floats, integers = np.dtype(np.float64), np.dtype(np.int64)
        for arm, observer in observers.items():
            budget = self.spec.source_budget if arm == "source" else self.spec.steps  # the source may learn longer
            shapes[f"curve_{arm}"] = ((-(-budget // self.spec.episode),), floats)
            if save_tables:
                table = (*observer.shape, len(observer.actions))
                shapes[f"q_{arm}"], shapes[f"counts_{arm}"] = (table, floats), (table, integers)
            if save_transitions:  # (state, action, next, reward, count) rows, as many as the run's distinct steps
                shapes[f"transitions_{arm}"] = ((-1, 5), integers)
        if self.spec.transfer == "rules":  # the source's rules kept and dropped in the run
            shapes["rules_kept_dropped"] = ((2,), integers)
        return shapes

    def tick(self) -> Callable[[int], None] | None:
        """A ``train`` progress callback that reports the env-steps each finished run took."""
        report = self.on_steps
        if report is None:
            return None
        finished = [0]

        def tick(done: int) -> None:
            report((done - finished[0]) * self.spec.steps)
            finished[0] = done
        return tick

    def observer(self, arm: str) -> Observer:
        """The observer of an arm (source, target, baseline or a compared arm)."""
        if arm == "source":
            return self.source_obs
        if arm in ("target", "baseline"):
            return self.target_obs
        names = [f"{a.agent}_{a.learner}" for a in self.spec.compare]
        return self.compare_obs[names.index(arm)]

    def fixed_source(self, record: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The source used by every run (shared, aggregate or from a file), or None; with ``record``, a
        source trained here also keeps its transitions (``source_transitions``)."""
        spec = self.spec
        if self.shared is not None and not (record and self.source_transitions is None
                                            and spec.source.table is None):
            return self.shared
        if spec.source.table is not None:
            table = load_table(spec.source.table, self.source_obs)
            if table.runs is not None and table.runs != spec.runs:
                raise DataError(f"{spec.source.table} holds {table.runs} tables; experiment '{spec.name}' "
                                f"has {spec.runs} runs (give one table, or one per run)")
            self.shared = (table.q, table.counts, np.zeros((0, 0)))
        elif spec.sources in ("shared", "aggregate"):
            k = 1 if spec.sources == "shared" else spec.aggregate
            result = self._train(self.source_obs, spec.source.learner, k, self.source_seeds[:k],
                                 steps=spec.source_budget, record=record)
            self.source_transitions = result.transitions
            q, counts = aggregate(result.q, result.counts) if k > 1 else (result.q[0], result.counts[0])
            self.shared = (q, counts, result.food.astype(np.float64))
        return self.shared

    def _train(self, observer: Observer, learner: str, runs: int, seeds: list[np.random.SeedSequence],
               start: np.ndarray | None = None, steps: int | None = None, record: bool = False) -> Result:
        budget = Budget(steps or self.spec.steps, runs, self.spec.episode)
        spec = self.model.learner(learner)
        fixed = learner_model(self.interpretation, spec, observer) if spec.plans else None
        return train(observer, spec, budget, seeds, start, jobs=self.jobs, executor=self.pool,
                     progress=self.tick(), record_transitions=record, world_model=fixed)

    def batch(self, a: int, b: int, keep_tables: bool, keep_transitions: bool = False) -> list[dict[str, np.ndarray]]:
        """Run the runs a..b-1 of every arm (with ``keep_transitions``, each learning arm's transitions too)."""
        spec, n = self.spec, b - a
        fixed = self.fixed_source(keep_transitions)
        out: list[dict[str, np.ndarray]] = [{} for _ in range(n)]
        if fixed is None:
            source = self._train(self.source_obs, spec.source.learner, n, self.source_seeds[a:b],
                                 steps=spec.source_budget, record=keep_transitions)
            source_q, source_counts = source.q, source.counts
            for i in range(n):
                out[i]["curve_source"] = source.food[i].astype(np.float64)
                if source.transitions is not None:
                    out[i]["transitions_source"] = run_rows(source.transitions, i)
        else:
            q, counts, _ = fixed
            per_run = q.ndim == len(self.mapping.source_shape) + 2
            source_q = q[a:b] if per_run else np.broadcast_to(q, (n, *q.shape))
            source_counts = counts[a:b] if per_run else np.broadcast_to(counts, (n, *counts.shape))
        seeds = self.target_seeds[a:b]
        n_actions = len(self.target_obs.actions)
        init = initial_tables(self.target_init, self.target_obs.n_states, n_actions, seeds)
        shape = (*self.target_obs.shape, n_actions)
        starts = []
        for i in range(n):
            q_i, c_i = source_q[i], source_counts[i]
            if self.images:  # pool the experience with its symmetric images
                q_i, c_i = symmetrize(q_i, c_i, self.images)
            if spec.transfer == "rules":
                start_i, kept, dropped = rules_transfer(q_i, c_i, self.mapping, spec.rules, init[i].reshape(shape),
                                                        source_mask=self.source_obs.allowed,
                                                        target_mask=self.target_obs.allowed,
                                                        margin=spec.rule_margin, min_support=spec.rule_support)
                starts.append(start_i)
                out[i]["rules_kept_dropped"] = np.array([kept, dropped], dtype=np.int64)
                continue
            starts.append(transfer(q_i, c_i, self.mapping, spec.transfer, init[i].reshape(shape), spec.counting,
                                   source_mask=self.source_obs.allowed, target_mask=self.target_obs.allowed))
        start = np.stack(starts)
        target = self._train(self.target_obs, spec.target.learner, n, seeds, start, record=keep_transitions)
        baseline = self._train(self.target_obs, spec.target.learner, n, seeds, record=keep_transitions)
        results = {"target": target, "baseline": baseline}
        for j, arm in enumerate(spec.compare):
            results[f"{arm.agent}_{arm.learner}"] = self._train(self.compare_obs[j], arm.learner, n,
                                                                 self.compare_seeds[j][a:b], record=keep_transitions)
        for i in range(n):
            for arm_name, result in results.items():
                out[i][f"curve_{arm_name}"] = result.food[i].astype(np.float64)
                if keep_tables:
                    out[i][f"q_{arm_name}"] = result.q[i]
                    out[i][f"counts_{arm_name}"] = result.counts[i]
                if result.transitions is not None:
                    out[i][f"transitions_{arm_name}"] = run_rows(result.transitions, i)
            if keep_tables and fixed is None:
                out[i]["q_source"] = source_q[i]
                out[i]["counts_source"] = source_counts[i]
        return out


def make_plan(model: Model, spec: ExperimentSpec | TeamSpec, jobs: int, interpretation: Any,
              batch: int | None = None) -> Any:
    """The plan of a transfer experiment (its arms) or of a team experiment (its members)."""
    if isinstance(spec, TeamSpec):
        return TeamPlan(model, spec, jobs, interpretation)
    return TransferPlan(model, spec, jobs, interpretation, batch)
