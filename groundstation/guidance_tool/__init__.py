"""The terminal-guidance analysis tool (``parafoil-guidance``): ground side, never flown.

* ``cli.py``: the command line (``solve`` JSON Lines problems, ``sweep`` one boundary
  condition and plot, ``mc`` the Monte Carlo class table of the thesis' Table 7);
* ``scenarios.py``: the random thesis-style problem generator and the reference checks
  (the exhaustive scan of the thesis' family, the thesis' Nelder-Mead local search, the
  Dubins physical limit).

Both run the onboard guidance core (``flightsw.guidance``) unchanged; this is the one place on
the ground side that imports flightsw, and it imports only flightsw's pure cores
(tests/test_import_rule.py checks it). Search tools (scipy.optimize) and plotting
(matplotlib) live here, not in flightsw.
"""
