"""`arbench serve` serves the viewer beside the API, from the installed viser client (no network)."""
from __future__ import annotations

import httpx

from tests.viewer.live_serve import arbench_serve, viewer_url_in_log


def test_serve_prints_the_viewer_url_and_serves_the_client_offline(tmp_path):
    with arbench_serve(tmp_path / "serve") as url:
        viewer = viewer_url_in_log(tmp_path / "serve")
        assert viewer is not None and viewer.startswith("http://127.0.0.1:") and not viewer.startswith(url)
        page = httpx.get(viewer, timeout=30)
        assert page.status_code == 200 and "<html" in page.text.lower()
        # every script and stylesheet the page loads is relative: served by the viewer itself
        assert "https://" not in page.text.split("<body")[0]
        missing = httpx.get(f"{url}/viewer/executions/no-such-id", follow_redirects=False, timeout=30)
        assert missing.status_code == 404
        assert missing.headers["content-type"].startswith("application/problem+json")
        assert "no-such-id" in missing.json()["detail"]
