"""``tune``: gains searched by Optuna over fleets of seeded flights.

:mod:`.space` (the SPACE file: which gains, which ranges), :mod:`.cost` (the documented
cost of a trial's K draws), :mod:`.evaluate` (flying a batch of trials), :mod:`.study`
(ask/tell on any Optuna storage, the budget of trials), :mod:`.report` (the best gains as a
vehicle YAML, the summary and the plots).
"""
