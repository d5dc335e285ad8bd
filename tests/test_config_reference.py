"""The field reference the documentation renders from the scenario and campaign dataclasses."""

import dataclasses
import re
from dataclasses import dataclass, field

from quad_drake.campaign.config import CampaignConfig
from quad_drake.config_reference import blocks, field_comments, render_markdown, undocumented
from quad_drake.scenario import Scenario


@dataclass
class _Inner:
    gain: float = 2.0  # 1/s, the inner gain


@dataclass
class _Outer:
    """An example block.

    More text that is not the summary.
    """

    # The mass, in kg: a comment above,
    # on two lines.
    mass: float = 1.5
    name: str = "os4"  # beside
    points: list[float] = field(
        default_factory=lambda: [1.0, 2.0],
    )  # closing a wrapped field
    inner: _Inner = field(default_factory=_Inner)

    bare: int = 3

    def method(self) -> None:  # not a field
        pass


def test_comments_above_beside_and_after_a_wrapped_field():
    assert field_comments(_Outer) == {
        "mass": "The mass, in kg: a comment above, on two lines.",
        "name": "beside",
        "points": "closing a wrapped field",
        "inner": "",
        "bare": "",
    }


def test_blocks_types_defaults_and_nesting():
    root, inner = blocks(_Outer)
    assert (root.path, root.schema, root.summary) == ("", "_Outer", "An example block.")
    rows = {f.name: f for f in root.fields}
    assert (rows["mass"].type, rows["mass"].default) == ("float", "1.5")
    assert (rows["name"].type, rows["name"].default) == ("str", "os4")
    assert (rows["points"].type, rows["points"].default) == ("list[float]", "[1.0, 2.0]")
    assert rows["inner"].block == "inner" and rows["inner"].default == ""
    assert inner.path == "inner" and [f.name for f in inner.fields] == ["gain"]
    assert undocumented(_Outer) == ["inner", "bare"]


def _reachable(obj, path=""):
    """Every dataclass path below a default instance, walked independently of blocks()."""
    yield path
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        child = f"{path}.{f.name}" if path else f.name
        if dataclasses.is_dataclass(value):
            yield from _reachable(value, child)


def test_the_scenario_reference_covers_every_block_and_field():
    listed = {b.path: b for b in blocks(Scenario)}
    for path in _reachable(Scenario()):
        obj = Scenario()
        for part in filter(None, path.split(".")):
            obj = getattr(obj, part)
        assert path in listed, path
        assert [f.name for f in listed[path].fields] == [f.name for f in dataclasses.fields(obj)], (
            path
        )
    # the pydrake config class is listed with its own fields
    assert {f.name for f in listed["simulator"].fields} >= {"integration_scheme", "accuracy"}


def test_every_scenario_and_campaign_field_is_described():
    assert undocumented(Scenario) == []
    assert undocumented(CampaignConfig) == []


def test_the_markdown_links_resolve_to_its_own_labels():
    for schema, title in ((Scenario, "scenario"), (CampaignConfig, "campaign")):
        text = render_markdown(schema, title)
        labels = re.findall(r"^\(([\w-]+)\)=$", text, re.MULTILINE)
        assert len(labels) == len(set(labels)) == len(blocks(schema))
        assert all(label.startswith(f"{title}-") for label in labels)
        links = set(re.findall(r"\]\(#([\w-]+)\)", text))
        assert links and links <= set(labels)
