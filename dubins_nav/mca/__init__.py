"""The model-agnostic engine: locally consistent Markov chains, value iteration, policy evaluation."""

from .chain import BlockModel, Chain, End, GridTooLarge, build_chain, chain_law
from .solve import Result, SolverStats, optimal_value, policy_evaluation

__all__ = ["BlockModel", "Chain", "End", "GridTooLarge", "Result", "SolverStats", "build_chain", "chain_law",
           "optimal_value", "policy_evaluation"]
