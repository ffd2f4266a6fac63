"""dubins-nav: safe, scalable navigation of Dubins vehicles under uncertainty."""

__version__ = "0.1.0"
