"""mkdocs hooks of the documentation site (mkdocs.yml): hmdyn's docstrings name code the Sphinx
way (``:class:`Result```, ``:func:`~hmdyn.api.load```), which mkdocstrings renders as the
role's text before the name; the role (and Sphinx's ``~``) is dropped, the name stays code."""

import re

_ROLE = re.compile(r":(?:class|func|mod|meth|attr|data|exc|obj):<code>~?")


def on_page_content(html, **kwargs):
    """The page's HTML without the Sphinx role prefixes."""
    return _ROLE.sub("<code>", html)
