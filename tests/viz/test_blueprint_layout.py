"""The Rerun layout reads at 1600 x 1000: plots by topic in tabs of at most four, every
plot in a tab, and no panel for an element the machine lacks."""

from __future__ import annotations

import dataclasses

from washsim3d.machine.parameter_sets import parameter_set
from washsim3d.viz import blueprint as bp


def test_every_plot_is_in_a_tab_of_at_most_four():
    placed = {g.path for _, groups in bp.TABS for g in groups}
    assert placed == {g.path for g in bp.PLOT_GROUPS}
    assert all(len(groups) <= 4 for _, groups in bp.TABS)
    assert bp.TABS[0][0] == "Walk"  # the tab that opens


def test_no_mr_voltage_panel_without_mr_dampers():
    passive = parameter_set("thesis_2002_designed")
    mr = dataclasses.replace(passive, suspension=dataclasses.replace(passive.suspension, damper_kind="mr"))
    assert not bp.shown(bp.MR_VOLTS, passive) and bp.shown(bp.MR_VOLTS, mr)
    assert all(bp.shown(g, passive) for g in bp.PLOT_GROUPS if g is not bp.MR_VOLTS)
    assert "MR filtered voltage [V]" not in _view_names(bp.make_blueprint(passive))
    assert "MR filtered voltage [V]" in _view_names(bp.make_blueprint(mr))
    assert "MR filtered voltage [V]" in _view_names(bp.make_blueprint())  # machine unknown: all


def _view_names(blueprint) -> set[str]:
    def walk(container):
        for item in getattr(container, "contents", None) or []:
            yield item
            yield from walk(item)

    return {str(item.name) for item in walk(blueprint.root_container) if getattr(item, "name", None)}
