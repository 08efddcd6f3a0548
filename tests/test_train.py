"""semiotics.learning.train: determinism, jobs, initial tables, learning sanity."""

import numpy as np
import pytest

from semiotics import ConfigurationError, DataError
from tests.conftest import train_agent


def test_same_seed_gives_identical_results(paper_model):
    a = train_agent(paper_model, "typeA", "greedy", "paper", steps=5000, runs=3, seed=11)
    b = train_agent(paper_model, "typeA", "greedy", "paper", steps=5000, runs=3, seed=11)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.counts, b.counts) and np.array_equal(a.food, b.food)
    c = train_agent(paper_model, "typeA", "greedy", "paper", steps=5000, runs=3, seed=12)
    assert not np.array_equal(a.food, c.food)


@pytest.mark.parametrize("learner", ["greedy", "boltz"])
def test_any_number_of_jobs_gives_bit_identical_results(paper_model, learner):
    one = train_agent(paper_model, "typeB", learner, "paper", steps=4000, runs=5, seed=7, jobs=1)
    two = train_agent(paper_model, "typeB", learner, "paper", steps=4000, runs=5, seed=7, jobs=2)
    three = train_agent(paper_model, "typeB", learner, "paper", steps=4000, runs=5, seed=7, jobs=3)
    for other in (two, three):
        assert np.array_equal(one.q, other.q) and np.array_equal(one.counts, other.counts)
        assert np.array_equal(one.food, other.food)


def test_a_run_does_not_depend_on_how_many_runs_there_are(paper_model):
    few = train_agent(paper_model, "typeB", "greedy", "paper", steps=3000, runs=2, seed=9)
    many = train_agent(paper_model, "typeB", "greedy", "paper", steps=3000, runs=4, seed=9)
    assert np.array_equal(few.q, many.q[:2]) and np.array_equal(few.food, many.food[:2])


def test_initial_table_is_used_and_checked(paper_model):
    table = np.full((1, 3, 3, 3, 3, 5), 0.5)
    result = train_agent(paper_model, "typeB", "greedy", "paper", steps=10, runs=2, seed=1, initial_table=table)
    untouched = result.counts == 0
    assert np.all(result.q[untouched] == 0.5)
    with pytest.raises(DataError, match="must have shape"):
        train_agent(paper_model, "typeB", "greedy", "paper", steps=10, runs=1, initial_table=np.zeros((3, 5)))


def test_counts_sum_to_steps_and_food_bins_to_rewards(paper_model):
    result = train_agent(paper_model, "xy", "greedy", "paper", steps=2500, runs=2, seed=4, episode=1000)
    assert result.counts.reshape(2, -1).sum(axis=1).tolist() == [2500, 2500]
    assert result.food.shape == (2, 3)
    assert result.q.shape == (2, 15, 15, 5)


def test_bad_arguments_are_configuration_errors(paper_model):
    with pytest.raises(ConfigurationError, match="steps must be a positive integer"):
        train_agent(paper_model, "typeB", "greedy", "paper", steps=0)
    with pytest.raises(Exception, match="unknown learner 'gredy'"):
        train_agent(paper_model, "typeB", "gredy", "paper", steps=10)


def test_a_typeA_argmax_learner_improves_over_100k_steps(paper_model):
    result = train_agent(paper_model, "typeA", "greedy", "paper", steps=100_000, runs=4, seed=2024)
    curve = result.food.mean(axis=0)
    first, last = curve[:10].mean(), curve[-10:].mean()
    assert last > 1.5 * first, (first, last)


def test_initial_tables_are_a_pure_function_of_the_seeds(paper_model):
    from semiotics.learning.train import initial_tables
    from semiotics.worlds.rng import run_seeds

    seeds = run_seeds(3, 2)
    first = initial_tables(paper_model.learner("greedy"), 81, 5, seeds)
    assert np.array_equal(first, initial_tables(paper_model.learner("greedy"), 81, 5, seeds))
