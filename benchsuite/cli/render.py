"""What the commands print alike: the consoles (stdout; stderr for errors) and the
formatting of figures."""

from rich.console import Console

console = Console()
errors = Console(stderr=True, soft_wrap=True)  # messages stay one line per problem


FIGURE_MEANINGS = {
    "intervention_rate": "psi: share of steps in human control",
    "human_steps": "steps in human control",
    "takeovers": "takeover starts",
    "epsilon_hat": "share of human actions that violate C",
    "kappa_hat": "share of undesired proposals let through (decision steps)",
    "kappa_joint_hat": "share of all steps with an undesired proposal let through (eq. 5)",
    "false_alarm_hat": "share of compliant proposals taken over (decision steps)",
    "violations_discounted": "S: mean discounted violations per completed episode (eq. 2)",
    "bound": "(kappa_joint_hat + epsilon_hat * psi) / (1 - gamma) (eq. 7)",
    "bound_holds": "S <= bound",
    "bound_discounted": "eq. 7 with the shares weighted by gamma^t in each episode",
    "bound_discounted_holds": "S <= bound_discounted (true for exact accounting)",
    "episodes": "completed episodes",
    "success_rate": "completed episodes solved under shared control",
    "unrealised_mistakes": "mistakes that no draw could make violate C",
}


def fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)
