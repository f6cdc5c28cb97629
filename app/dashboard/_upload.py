"""Refusing an oversized upload by its announced size, before its bytes are buffered.

viser 1.1's upload button sends ``FileTransferStartUpload`` (with the file's
``size_bytes``) and then the file in parts of 512 KB; viser's GUI API buffers every
part and calls ``on_upload`` only with the whole file, so a size check in
``on_upload`` comes after the memory is spent. viser has no public hook for the
start message, so :func:`refuse_large_uploads` registers one more handler for it on
the tab's own connection (after viser's own): when the announced size is over the
limit it drops viser's transfer record, so the parts that follow are ignored and
never buffered, acknowledges the transfer so the page's progress notice closes,
and reports the refusal. If a later viser changes these internals, the guard says
so (returns False) and the loader's own size check still refuses the file after
buffering.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser


def refuse_large_uploads(
    client: viser.ClientHandle, button: viser.GuiUploadButtonHandle, *, limit: int, refused: Callable[[str, int], None]
) -> bool:
    """Refuse uploads to ``button`` announced larger than ``limit`` bytes.

    Args:
        client: The tab.
        button: Its upload button.
        limit: Largest accepted file [bytes].
        refused: Called with (file name, announced bytes) for each refused upload
            (in viser's event loop: keep it short).

    Returns:
        Whether the guard is installed (False: this viser's internals differ).
    """
    try:
        from viser._messages import FileTransferPartAck, FileTransferStartUpload
    except ImportError:
        return False
    conn: Any = getattr(client, "_websock_connection", None)
    transfers: Any = getattr(client.gui, "_current_file_upload_states", None)
    button_id = getattr(getattr(button, "_impl", None), "uuid", None)
    if conn is None or not isinstance(transfers, dict) or button_id is None or not hasattr(conn, "register_handler"):
        return False

    def on_start(client_id: Any, message: Any) -> None:
        if message.source_component_uuid != button_id or message.size_bytes <= limit:
            return
        transfers.pop(message.transfer_uuid, None)  # the parts that follow find no transfer and are dropped
        size = int(message.size_bytes)
        conn.queue_message(
            FileTransferPartAck(
                source_component_uuid=message.source_component_uuid,
                transfer_uuid=message.transfer_uuid,
                transferred_bytes=size,
                total_bytes=size,
            )
        )
        refused(str(message.filename), size)

    conn.register_handler(FileTransferStartUpload, on_start)
    return True
