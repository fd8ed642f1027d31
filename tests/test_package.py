"""The package's outside: every module reachable from ``import agv``, and the evaluation names."""

from __future__ import annotations

import importlib

import pytest

import agv
from agv import evaluation

HOMES = ("metrics", "montecarlo", "bound", "van_trees", "observability", "model")


@pytest.mark.parametrize("name", agv.__all__)
def test_every_public_name_is_reachable(name):
    assert getattr(agv, name) is not None
    assert name in dir(agv)


def test_an_unknown_attribute_is_refused():
    with pytest.raises(AttributeError, match="no attribute 'evaluations'"):
        agv.evaluations  # noqa: B018


@pytest.mark.parametrize("name", sorted(set(evaluation.__all__) - {"ANGLE_STATES"}))
def test_evaluation_names_are_their_home_modules_objects(name):
    """``agv.evaluation`` defines nothing: each name is the object its home module defines."""
    value = getattr(evaluation, name)
    assert value.__module__ in {f"agv.{home}" for home in HOMES}
    assert getattr(importlib.import_module(value.__module__), name) is value


def test_evaluation_angle_states_are_the_models():
    assert evaluation.ANGLE_STATES is agv.model.ANGLE_STATES
