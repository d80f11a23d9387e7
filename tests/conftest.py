"""The suite's shared settings: the fuzz's seed and example count, printed in pytest's header (the seed is
drawn once, in the process that starts the suite, and handed to its workers through the environment); and
Ctrl-C's default action for the commands the tests interrupt."""
import os
import random
import signal

# A shell starts a background job (`make test-repeat 20 &`, nohup, cron) with SIGINT ignored, and every
# process it starts inherits that: Python then installs no KeyboardInterrupt, and the tests that send a
# Ctrl-C wait for a command that ignores it (the cause of one failure in a background test-repeat). The
# suite's processes take Ctrl-C's action back, so that the commands they start have it, as from a terminal.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

if not os.environ.get("BOUNDING_FUZZ_SEED"):
    os.environ["BOUNDING_FUZZ_SEED"] = str(random.SystemRandom().randrange(2**32))
FUZZ_SEED = int(os.environ["BOUNDING_FUZZ_SEED"])
FUZZ_EXAMPLES = int(os.environ.get("BOUNDING_FUZZ_EXAMPLES") or 6)


def pytest_report_header(config):
    return (f"fuzz: seed {FUZZ_SEED}, {FUZZ_EXAMPLES} examples a domain test (repeat or lengthen a run with "
            "BOUNDING_FUZZ_SEED, BOUNDING_FUZZ_EXAMPLES; make fuzz)")
