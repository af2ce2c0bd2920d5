"""Wyoming uris: what pfea accepts for [asr] uri, a voice's uri and `pfea serve --wyoming`."""

from __future__ import annotations

import pytest

from pfea_cli.speech.wyoming import check_uri


@pytest.mark.parametrize(
    "uri", ["tcp://127.0.0.1:10300", "tcp://whisper.lan:10300", "unix:///run/w.sock"]
)
def test_good_uris_pass(uri) -> None:
    assert check_uri(uri, "[asr] uri") == uri


@pytest.mark.parametrize(
    "uri",
    [
        "",
        "127.0.0.1:10300",
        "tcp://127.0.0.1",
        "tcp://:10300",
        "tcp://h:port",
        "http://h:1",
        "stdio://",
    ],
)
def test_bad_uris_name_the_setting_and_the_form(uri) -> None:
    with pytest.raises(ValueError) as err:
        check_uri(uri, "uri in voices/ha.toml")
    assert str(err.value) == (
        f"uri in voices/ha.toml must look like tcp://HOST:PORT or unix:///PATH, not {uri!r}"
    )
