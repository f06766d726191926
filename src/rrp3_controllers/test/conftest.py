"""Shared fixtures of the law tests: the robot and the laws' default parameters.

(The closed-loop tests of the laws against the plant live in rrp3_sim's
test/laws/, since the plant is rrp3_sim's: no test here imports a package
that depends on this one.)
"""
from rrp3_controllers.testing import defaults, robot  # noqa: F401 - fixtures
