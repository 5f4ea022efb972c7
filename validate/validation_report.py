"""The report's validation section: the checks of ``skyref validate``, from its ``validation.json``.

One table row per check: its name, what it compares, its figure (name and value), its tolerance,
PASS or FAIL, and its seconds; under it the check's own ``details`` folded in a ``<details>`` as
JSON. Above the table: the variant (quick or full), the overall verdict, the total seconds and the
package versions it ran with. Every string from the file goes through ``html.escape``.

``section`` returns the HTML ("" without a validation document).
"""

import json
from html import escape
from typing import Any


def _verdict(passed: bool) -> str:
    return '<span class="pass">PASS</span>' if passed else '<span class="fail">FAIL</span>'


def _row(check: dict[str, Any]) -> str:
    details = json.dumps(check.get("details", {}), indent=1, sort_keys=True, ensure_ascii=False)
    return (f"<tr><td><code>{escape(str(check['name']))}</code></td><td>{escape(str(check.get('compares', '')))}"
            f'<details><summary class="small">details</summary><pre class="small">{escape(details)}</pre>'
            f"</details></td><td>{escape(str(check['figure_name']))} = {check['figure']:.3g}</td>"
            f"<td class=\"num\">{check['tolerance']:.3g}</td><td>{_verdict(bool(check['passed']))}</td>"
            f"<td class=\"num\">{check['seconds']:.1f}</td></tr>")


def section(validation: dict[str, Any] | None) -> str:
    """The "Validation" section of a ``validation.json`` document (module docstring).

    Parameters
    ----------
    validation : dict or None
        The document (``validate.checks.read_validation``).

    Returns
    -------
    str
        HTML; "" without a document.
    """
    if not validation:
        return ""
    checks = validation["checks"]
    failed = sum(not c["passed"] for c in checks)
    versions = ", ".join(f"{escape(str(k))} {escape(str(v))}" for k, v in validation.get("versions", {}).items())
    return "\n".join([
        '<section id="validation"><h2>Validation</h2>',
        f'<p class="meta"><code>skyref validate</code> ({escape(str(validation["variant"]))}): '
        f"{len(checks) - failed}/{len(checks)} checks passed, {_verdict(bool(validation['passed']))}, "
        f"{validation.get('seconds', 0.0):.1f} s; {versions}. A check passes when its figure is finite and "
        "at most its tolerance.</p>",
        '<div class="scroll"><table class="board validation">',
        "<tr><th>check</th><th>compares</th><th>figure</th><th>tolerance</th><th>verdict</th><th>seconds</th></tr>",
        *(_row(c) for c in checks),
        "</table></div>",
        "</section>"])
