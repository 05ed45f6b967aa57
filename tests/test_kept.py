"""The bounded least-recently-used store behind the package's caches."""
from urva_exudyn.kept import Kept


def test_the_least_recently_used_go_first_and_a_value_over_the_bound_is_not_kept():
    kept = Kept(10, size=len)
    kept.put("a", "xxxx")
    kept.put("b", "xxxx")
    assert kept.get("a") == "xxxx"              # now the most recently used
    kept.put("c", "xxxx")                       # 12 > 10: "b" goes
    assert (kept.get("b"), kept.get("a"), kept.get("c")) == (None, "xxxx", "xxxx")
    assert kept.total == 8 and len(kept) == 2 and (kept.hits, kept.misses) == (3, 1)
    kept.put("d", "x" * 11)                     # alone over the bound: not kept, nothing evicted
    assert kept.get("d") is None and len(kept) == 2
    kept.put("a", "xx")                         # replacing a value updates the total
    assert kept.total == 6
    none = Kept(0)
    none.put("a", 1)
    assert none.get("a") is None
