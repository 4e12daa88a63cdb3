"""Teleoperation: a real person in the loop, through the browser (`benchsuite teleop`).

The agent acts in a training session paced to a fixed real-time rate; a person watches a
schematic view of the state in a page the local server serves, takes over by holding a key or
a gamepad button and steers the hand. One module per job:

    messages  the page's messages, checked (malformed or hostile ones are rejected)
    bridge    the thread-safe exchange between the env loop and the server: the person's latest
              command, the latest state, pause and presence
    person    RemotePerson, the `Human` whose actions are the page's commands
    server    the asyncio websockets server (the page, its script, the socket) in a thread
    loop      the paced training session and the run's record (run folder and dataset)
"""
