"""Per-process ROS domain reservation (hilare.testing): concurrent runs never share a domain."""

import subprocess
import sys

from hilare.testing import reserve_domain_id


def test_reservations_in_one_process_differ_and_skip_the_excluded_id() -> None:
    first = reserve_domain_id(exclude=(5,))
    second = reserve_domain_id(exclude=(5,))
    assert first != second
    assert 5 not in (first, second)
    assert all(1 <= d <= 101 for d in (first, second))


def test_another_process_cannot_take_a_domain_this_one_holds() -> None:
    held = reserve_domain_id()
    code = (
        "import fcntl, os, tempfile\n"
        f"path = os.path.join(tempfile.gettempdir(), 'hilare-ros-domain-{held}.lock')\n"
        "handle = open(path, 'a')\n"
        "try:\n"
        "    fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
        "    print('taken')\n"
        "except OSError:\n"
        "    print('refused')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60).stdout.strip()
    assert out == "refused"
