"""The study engine's warm-start plan (experiments/study.py): every braking problem's parent is
the nearest earlier problem, its chain the parent and then the parent's own ancestors, and the
problems to solve include every unknown member of a needed problem's chain, so that each problem
sees the same neighbours in a first run, a resumed run or on any number of workers."""

from footwell.experiments.study import needed_braking, warm_chain, warm_start_parents

# five interiors on one factor, in order of first use: 40, 50, 45, 42, 48 deg
PROBLEMS = [(f"k{i}", {"vehicle.toepan.angle_deg": v}) for i, v in enumerate((40.0, 50.0, 45.0, 42.0, 48.0))]
SUPPORTS = {"vehicle.toepan.angle_deg": (40.0, 50.0)}


def test_parents_are_the_nearest_earlier_problems_ties_to_the_earliest():
    assert warm_start_parents(PROBLEMS, SUPPORTS) == [None, 0, 0, 0, 1]


def test_the_chain_is_the_parent_then_its_ancestors_nearest_first():
    parents = [None, 0, 1, 2, 3, 4]
    assert warm_chain(parents, 5) == [4, 3, 2]
    assert warm_chain(parents, 5, ancestors=0) == [4]
    assert warm_chain(parents, 1) == [0] and warm_chain(parents, 0) == []


def test_the_problems_to_solve_include_the_unknown_members_of_every_chain():
    problems = [(f"k{i}", {}) for i in range(6)]
    parents = [None, 0, 1, 2, 3, 4]
    # only k5 wanted, k4 known (say from an earlier run): k5's chain k4, k3, k2 needs k3 and k2,
    # and theirs k1 and k0
    assert needed_braking(problems, parents, ["k5"], {"k4"}) == {"k5", "k3", "k2", "k1", "k0"}
    assert needed_braking(problems, parents, ["k5"], {"k4", "k3", "k2"}) == {"k5"}
    assert needed_braking(problems, parents, ["k5"], {"k5"}) == set()
