"""The panel stock: summaries of a seeded stream, each panel regenerable on its own, and the
on-disk index that spares a later run generating the same panels again."""

from __future__ import annotations

import numpy as np
import pytest
from test_panel_regression import panel_digest

from linesim.config import PanelGeneratorConfig
from linesim.panels import generate_panels
from linesim.panels.stock import GeneratedStock, ListStock, materialise, summarize

CFG = PanelGeneratorConfig(duplicate_share=0.3, stepped_share=0.5)


def _rng(seed: int = 4) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])


@pytest.fixture(scope="module")
def reference():
    return generate_panels(40, _rng(), CFG)


def test_summaries_are_those_of_the_generated_panels(reference):
    stock = GeneratedStock(40, _rng(), CFG)
    for i, p in enumerate(reference):
        s = stock[i]
        assert s == summarize(p)
        assert [d.area for d in s.top] == [float(d.polygon.area) for d in p.top]
        assert [d.vertices for d in s.bottom] == [len(d.polygon.exterior.coords) - 1
                                                  for d in p.bottom]
    assert stock.generated == 40


def test_every_panel_regenerates_bit_for_bit_on_its_own(reference):
    stock = GeneratedStock(40, _rng(), CFG)
    stock[39]
    # out of order, from the recipes (the state of the generator before each panel)
    for i in (37, 3, 20, 0, 39):
        assert panel_digest(stock.recipe(i).make()) == panel_digest(reference[i])


def test_the_index_is_read_back_and_extended(tmp_path, reference):
    first = GeneratedStock(25, _rng(), CFG, index=tmp_path)
    summaries = first[0:25]
    first.close()
    assert first.generated == 25 and len(list(tmp_path.glob("stock-*.npz"))) == 1
    again = GeneratedStock(40, _rng(), CFG, index=tmp_path)
    assert again[0:25] == summaries
    assert again.generated == 0
    assert panel_digest(materialise(again.source(24))) == panel_digest(reference[24])
    # beyond the index the stream goes on where it stopped: the same panels as in one go
    assert again[25:40] == [summarize(p) for p in reference[25:40]]
    assert again.generated == 15
    again.close()
    third = GeneratedStock(40, _rng(), CFG, index=tmp_path)
    assert third[0:40] == [summarize(p) for p in reference] and third.generated == 0


def test_indexed_panels_are_kept_as_arrays_and_summarised_when_asked_for(
        tmp_path, reference, monkeypatch):
    """A stock over its index holds the index's arrays and a few summaries made from them,
    not a summary of every indexed panel; the summaries, the recipes and the index written
    after extending it are those of the stream generated in one go."""
    from linesim.panels import stock as stock_module

    monkeypatch.setattr(stock_module, "KEPT_SUMMARIES", 5)
    first = GeneratedStock(30, _rng(), CFG, index=tmp_path)
    first[29]
    first.close()
    again = GeneratedStock(40, _rng(), CFG, index=tmp_path)
    want = [summarize(p) for p in reference]
    assert [again[i] for i in (29, 0, 13, 13, 28)] == [want[i] for i in (29, 0, 13, 13, 28)]
    assert again[0:40] == want and again.generated == 10
    assert len(again._built) <= 5 and len(again._summaries) == 10
    for i in (0, 17, 29, 30, 39):  # indexed, and generated beyond the index
        assert panel_digest(again.recipe(i).make()) == panel_digest(reference[i])
    again.close()
    assert again[0:40] == want and not again._summaries  # (all indexed now)
    third = GeneratedStock(40, _rng(), CFG, index=tmp_path)
    assert third[39] == want[39] and third.generated == 0
    assert panel_digest(third.recipe(35).make()) == panel_digest(reference[35])


def test_another_seed_or_setting_has_its_own_index(tmp_path):
    GeneratedStock(3, _rng(4), CFG, index=tmp_path)[2]
    a = GeneratedStock(3, _rng(4), CFG, index=tmp_path)
    a[2]
    a.close()
    b = GeneratedStock(3, _rng(5), CFG, index=tmp_path)
    c = GeneratedStock(3, _rng(4), PanelGeneratorConfig(), index=tmp_path)
    assert b[0] != a[0] and c[0] != a[0]
    assert b.generated == 1 and c.generated == 1


def test_a_damaged_index_is_ignored_and_rewritten(tmp_path, reference):
    s = GeneratedStock(5, _rng(), CFG, index=tmp_path)
    s[4]
    s.close()
    (path,) = tmp_path.glob("stock-*.npz")
    path.write_bytes(path.read_bytes()[:100])
    again = GeneratedStock(5, _rng(), CFG, index=tmp_path)
    assert again[4] == summarize(reference[4]) and again.generated == 5
    again.close()
    assert GeneratedStock(5, _rng(), CFG, index=tmp_path)[0:5] == again[0:5]


def test_list_stock_hands_out_the_panels_themselves(reference):
    stock = ListStock(reference[:3])
    assert len(stock) == 3 and stock[1] == summarize(reference[1])
    assert stock.source(2) is reference[2]
    with pytest.raises(IndexError):
        stock[3]


def test_program_workers_run_below_the_simulation(reference):
    import os

    from linesim.config import ProgramConfig
    from linesim.plant.programs import WORKER_NICENESS, ProgramProvider

    provider = ProgramProvider(ListStock(reference[:2]), ["top"], ProgramConfig(), workers=2)
    try:
        worker = provider._pool.submit(os.nice, 0).result()
    finally:
        provider.close()
    assert worker == min(os.nice(0) + WORKER_NICENESS, 19)

