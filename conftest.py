"""Session set-up shared by every test (tests/ and the packages' test folders)."""

import signal

# A test run started in the background of a non-interactive shell (`cmd &`) inherits SIGINT
# ignored, and so would every process a test starts: the Ctrl-C tests would then send a
# signal nobody receives. A terminal's Ctrl-C is what they test, so restore its default.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
