"""The bollard plugin's own tests: the element contract, and what a row of posts does."""

from __future__ import annotations

import math

import pytest
from asi_design_bollards import BOLLARD_ROW, BollardParams
from asi_design_bollards.bollard_row import post_centres

from asi_design.core.errors import PlanError
from asi_design.elements import apply_element
from asi_design.testing import check_element, reference_plan


def test_bollard_row_keeps_the_element_contract():
    check_element(BOLLARD_ROW, samples=6, seed=1)


def test_posts_are_evenly_spaced_from_start_to_end():
    centres = post_centres(BollardParams(start=(2.0, 1.0), end=(2.0, 4.0), spacing=1.4))
    assert len(centres) == 3  # 3 m at ~1.4 m: two gaps of 1.5 m
    assert centres[0] == (2.0, 1.0) and centres[-1] == (2.0, 4.0)
    assert math.isclose(centres[1][1], 2.5)


def test_posts_are_separate_discs_that_block_people_not_sight():
    plan = apply_element(
        reference_plan(), BOLLARD_ROW, {"start": [3, 6], "end": [9, 6], "spacing": 2.0, "diameter": 0.3}
    )
    posts = plan.obstacles[-1]
    assert (posts.blocks_shooter, posts.blocks_occupants, posts.blocks_sight) == (True, True, False)
    assert len(posts.area.geoms) == 4
    assert math.isclose(posts.area.area, 4 * math.pi * 0.15**2, rel_tol=0.02)


def test_spacing_smaller_than_a_post_is_refused():
    with pytest.raises(PlanError, match=r"elements\[0\]\.spacing: must exceed the post diameter"):
        apply_element(reference_plan(), BOLLARD_ROW, {"start": [3, 6], "end": [9, 6], "spacing": 0.5, "diameter": 0.8})
