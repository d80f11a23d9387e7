"""The suite's shared settings: the fuzz's seed and example count, printed in pytest's header. The seed is
drawn once, in the process that starts the suite, and handed to its workers through the environment."""
import os
import random

if not os.environ.get("BOUNDING_FUZZ_SEED"):
    os.environ["BOUNDING_FUZZ_SEED"] = str(random.SystemRandom().randrange(2**32))
FUZZ_SEED = int(os.environ["BOUNDING_FUZZ_SEED"])
FUZZ_EXAMPLES = int(os.environ.get("BOUNDING_FUZZ_EXAMPLES") or 6)


def pytest_report_header(config):
    return (f"fuzz: seed {FUZZ_SEED}, {FUZZ_EXAMPLES} examples a domain test (repeat or lengthen a run with "
            "BOUNDING_FUZZ_SEED, BOUNDING_FUZZ_EXAMPLES; make fuzz)")
