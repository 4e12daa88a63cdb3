"""The exchange between the env loop (one thread) and the page's server (another): the
person's latest command, the latest state of the run, the pause button and whether a page is
open. Every method is thread-safe; the loop waits here while the run is paused or no page is
open (a closed tab pauses the run, reopening the URL resumes it)."""

import logging
import threading

from benchsuite.teleop.messages import Command

log = logging.getLogger("benchsuite.teleop")


class Bridge:
    def __init__(self, action_dim: int):
        self.action_dim = action_dim
        self.idle = Command(False, (0.0,) * action_dim)
        self._lock = threading.Condition()
        self._command = self.idle
        self._state: dict = {}
        self._version = 0
        self._pages = 0
        self._paused = False
        self._closed = False
        self._frame: bytes | None = None  # the camera's latest JPEG
        self._frames = 0  # frames set so far
        self._camera_error: str | None = None
        self.rejected = 0  # messages rejected so far
        self.last_rejection = ""

    # --- the person's side (the server) ---------------------------------------------------

    def set_command(self, command: Command) -> None:
        with self._lock:
            self._command = command

    def set_paused(self, paused: bool) -> None:
        with self._lock:
            self._paused = paused
            self._lock.notify_all()

    def page_opened(self) -> None:
        with self._lock:
            self._pages += 1
            self._lock.notify_all()

    def page_closed(self) -> None:
        """A page went away: with none left the run pauses and the person lets go."""
        with self._lock:
            self._pages = max(0, self._pages - 1)
            if self._pages == 0:
                self._command = self.idle
            self._lock.notify_all()

    def reject(self, reason: str) -> None:
        with self._lock:
            self.rejected += 1
            self.last_rejection = reason
        log.warning("teleop: rejected a message from the page: %s", reason)

    def state(self) -> tuple[int, dict]:
        """(version, state): the version grows with every state the loop publishes."""
        with self._lock:
            return self._version, {**self._state, **self._live()}

    def frame(self) -> tuple[int, bytes | None]:
        """(number, JPEG): the camera's latest frame and how many were set before it."""
        with self._lock:
            return self._frames, self._frame

    # --- the camera's side (benchsuite.teleop.camera) ---------------------------------------

    def set_frame(self, jpeg: bytes) -> None:
        with self._lock:
            self._frame = jpeg
            self._frames += 1

    def set_camera_error(self, error: str) -> None:
        with self._lock:
            self._camera_error = error
            self._version += 1

    # --- the loop's side --------------------------------------------------------------------

    def command(self) -> Command:
        with self._lock:
            return self._command

    def publish(self, state: dict) -> None:
        with self._lock:
            self._state = state
            self._version += 1

    def live(self) -> bool:
        """A page is open and the run is not paused."""
        with self._lock:
            return self._pages > 0 and not self._paused and not self._closed

    def wait_live(self, timeout: float | None = None) -> bool:
        """Blocks while the run is paused or no page is open; whether it waited."""
        with self._lock:
            if (self._pages > 0 and not self._paused) or self._closed:
                return False
            self._version += 1  # the pages learn that the run waits
            while not ((self._pages > 0 and not self._paused) or self._closed):
                self._lock.wait(0.5 if timeout is None else timeout)  # Ctrl-C gets through
            return True

    def close(self) -> None:
        """The run is over: nothing waits any more."""
        with self._lock:
            self._closed = True
            self._version += 1
            self._lock.notify_all()

    def _live(self) -> dict:
        return {
            "paused": self._paused,
            "pages": self._pages,
            "rejected": self.rejected,
            "over": self._closed,
            "camera_error": self._camera_error,
        }
