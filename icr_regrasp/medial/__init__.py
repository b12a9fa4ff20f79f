"""The medial axis of the nodes: the exact L∞ Voronoi diagram and clearance."""

from ..core.caches import declare_cache

# the cache keys this module owns on every switching graph
declare_cache("voronoi", "medial: the L∞ Voronoi diagram of each node")
declare_cache("voronoi_pieces", "medial: diagrams of nodes restricted to some of their pieces "
              "(with those pieces), for the switch search")
