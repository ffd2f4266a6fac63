"""The model-agnostic engine: locally consistent Markov chains, value iteration, policy evaluation."""

from .chain import BlockModel, Chain, End, GridTooLarge, build_chain, chain_law
from .solve import Result, SolverStats, policy_evaluation, value_iteration

__all__ = ["BlockModel", "Chain", "End", "GridTooLarge", "Result", "SolverStats", "build_chain", "chain_law",
           "policy_evaluation", "value_iteration"]
