"""A scripted browser standing in for the person of `benchsuite teleop` (docs/teleop.md).

Starts `benchsuite teleop` with the given arguments, opens its URL in headless Chromium
(Debian's, through Selenium) and plays a simple person at the keyboard: when the page says
the agent is off course, it holds Space and steers the hand towards the goal with W/A/S/D/R/F
for at least HOLD_STEPS steps, then lets go. Usage:

    python docs/teleop_demo.py --task reach-v3 --rate 20 --env-steps 600 --results /tmp/demo
"""

import re
import subprocess
import sys
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.keys import Keys

HOLD_STEPS = 15
AXES = (("d", "a"), ("w", "s"), ("r", "f"))  # (+, -) keys of x, y, z
DEADBAND = 0.01


def main(arguments: list[str]) -> int:
    command = [sys.executable, "-m", "benchsuite.cli", "teleop", "--port", "0", *arguments]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, bufsize=1)
    assert server.stdout is not None
    url = None
    for line in server.stdout:
        print(line, end="")
        found = re.search(r"open (http://\S+)", line)
        if found:
            url = found.group(1)
            break
    if url is None:
        return server.wait()
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1000,860"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    held: set[str] = set()

    def hold(keys: set[str]) -> None:
        actions = ActionChains(driver)
        for key in held - keys:
            actions.key_up(key)
        for key in keys - held:
            actions.key_down(key)
        if keys != held:
            actions.perform()
        held.clear()
        held.update(keys)

    try:
        driver.get(url)
        until = -1
        while server.poll() is None:
            state = driver.execute_script("return window.teleop.state")
            if not state or "env_steps" not in state or state.get("over"):
                time.sleep(0.05)
                continue
            steps, obs = state["env_steps"], state["obs"]
            if state.get("agent_violation") and steps > until:
                until = steps + HOLD_STEPS
            if steps <= until:
                keys = {Keys.SPACE}
                for axis, (plus, minus) in enumerate(AXES):
                    gap = obs[-3 + axis] - obs[axis]
                    if abs(gap) > DEADBAND:
                        keys.add(plus if gap > 0 else minus)
                hold(keys)
            else:
                hold(set())
            time.sleep(0.02)
    finally:
        driver.quit()
    for line in server.stdout:
        print(line, end="")
    return server.wait()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
