"""Small search budgets that keep the fleet tests within their CPU share."""

SMALL_GA = {"generations": 25, "population": 16}
SMALL_PSO = {"iterations": 25, "particles": 16}
