"""Submit, watch and fetch orbitlab jobs over gRPC."""

from __future__ import annotations

import json
import math
from typing import Callable, Iterator, Mapping, Optional, Union

import grpc
from google.protobuf import json_format

from orbitlab.v1 import orbitlab_pb2 as pb
from orbitlab.v1 import orbitlab_pb2_grpc as pb_grpc

TERMINAL_STATES = frozenset(
    {pb.JOB_STATE_SUCCEEDED, pb.JOB_STATE_FAILED, pb.JOB_STATE_CANCELLED}
)

SpecLike = Union[pb.JobSpec, Mapping, str]


class OrbitlabError(Exception):
    """A call the server refused; `code` is the gRPC status code, `message` its reason."""

    def __init__(self, code: grpc.StatusCode, message: str):
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message


def _spec(spec: SpecLike) -> pb.JobSpec:
    if isinstance(spec, pb.JobSpec):
        return spec
    if isinstance(spec, str):
        spec = json.loads(spec)
    message = pb.JobSpec()
    json_format.ParseDict(spec, message)
    return message


def state_name(state: int) -> str:
    return pb.JobState.Name(state).removeprefix("JOB_STATE_")


def to_dict(message) -> dict:
    return json_format.MessageToDict(
        message, preserving_proto_field_name=True, including_default_value_fields=True
    )


MAX_RESULT_BYTES = 512 * 1024 * 1024


class OrbitlabClient:
    """A thin, typed wrapper of JobService. Every method raises OrbitlabError on refusal."""

    def __init__(self, target: str = "127.0.0.1:50051", timeout_s: float = 30.0,
                 token: Optional[str] = None, tls_ca: Optional[bytes] = None):
        """token: the bearer token of a server started with --tokens (sent as `authorization`
        metadata). tls_ca: PEM root certificate(s) of a server started with --tls-cert."""
        self.target = target
        self.timeout_s = timeout_s
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()
        # A stored result can hold up to the server's sample limit (200 000 rows by default) of
        # many columns: far past gRPC's default 4 MB for a received message.
        options = [("grpc.max_receive_message_length", MAX_RESULT_BYTES)]
        if tls_ca is not None:
            credentials = grpc.ssl_channel_credentials(root_certificates=tls_ca)
            self._channel = grpc.secure_channel(target, credentials, options=options)
        else:
            self._channel = grpc.insecure_channel(target, options=options)
        self._stub = pb_grpc.JobServiceStub(self._channel)

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "OrbitlabClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _call(self, method, request):
        try:
            return method(request, timeout=self.timeout_s, metadata=self._metadata)
        except grpc.RpcError as error:
            raise OrbitlabError(error.code(), error.details()) from None

    def submit(self, spec: SpecLike) -> pb.Job:
        return self._call(self._stub.SubmitJob, pb.SubmitJobRequest(spec=_spec(spec)))

    def get(self, job_id: str) -> pb.Job:
        return self._call(self._stub.GetJob, pb.GetJobRequest(id=job_id))

    def list(self, state: Optional[str] = None, page_size: int = 50,
             page_token: str = "") -> pb.ListJobsResponse:
        request = pb.ListJobsRequest(page_size=page_size, page_token=page_token)
        if state:
            name = state if state.startswith("JOB_STATE_") else "JOB_STATE_" + state.upper()
            request.state = pb.JobState.Value(name)
        return self._call(self._stub.ListJobs, request)

    def cancel(self, job_id: str) -> pb.Job:
        return self._call(self._stub.CancelJob, pb.CancelJobRequest(id=job_id))

    def result(self, job_id: str) -> pb.Result:
        return self._call(self._stub.GetResult, pb.GetResultRequest(id=job_id))

    def export(self, job_id: str, fmt: str = "csv", frame: str = "EME2000") -> bytes:
        """The result as the server formats it: "csv", "oem" (CCSDS OEM 3.0, orbit jobs), "aem"
        (CCSDS AEM 2.0, full-model attitude jobs), "czml" (CesiumJS, both) or "summary_csv"
        (the summary, one metric a row); the CCSDS files in
        `frame` (EME2000, GCRF, or MOD: the engine's own mean equator and equinox of the job's
        epoch)."""
        formats = {"csv": pb.EXPORT_FORMAT_CSV, "oem": pb.EXPORT_FORMAT_OEM, "aem": pb.EXPORT_FORMAT_AEM,
                   "czml": pb.EXPORT_FORMAT_CZML, "summary_csv": pb.EXPORT_FORMAT_SUMMARY_CSV}
        frames = {"EME2000": pb.EXPORT_FRAME_EME2000, "GCRF": pb.EXPORT_FRAME_GCRF, "MOD": pb.EXPORT_FRAME_MOD}
        if fmt not in formats:
            raise ValueError(f"format must be one of {sorted(formats)}")
        if frame not in frames:
            raise ValueError(f"frame must be one of {sorted(frames)}")
        request = pb.ExportResultRequest(id=job_id, format=formats[fmt], frame=frames[frame])
        return self._call(self._stub.ExportResult, request).content

    def presets(self) -> list:
        return list(self._call(self._stub.ListPresets, pb.ListPresetsRequest()).presets)

    def watch(self, job_id: str) -> Iterator[pb.JobEvent]:
        """Events of a job: what was already produced first, then live, until it finishes."""
        try:
            for event in self._stub.WatchJob(pb.WatchJobRequest(id=job_id), metadata=self._metadata):
                yield event
        except grpc.RpcError as error:
            raise OrbitlabError(error.code(), error.details()) from None

    def wait(self, job_id: str,
             on_event: Optional[Callable[[pb.JobEvent], None]] = None) -> pb.Job:
        """Follows the job's stream to its end and returns the final status."""
        last = None
        for event in self.watch(job_id):
            if on_event:
                on_event(event)
            if event.HasField("status"):
                last = event.status
        return last if last is not None else self.get(job_id)

    def health(self) -> str:
        """The standard grpc.health.v1 check of the whole server: SERVING, NOT_SERVING, ..."""
        check = self._channel.unary_unary(
            "/grpc.health.v1.Health/Check",
            request_serializer=lambda _: b"",  # HealthCheckRequest{service: ""}
            response_deserializer=lambda data: data,
        )
        try:
            response = check(None, timeout=self.timeout_s)
        except grpc.RpcError as error:
            raise OrbitlabError(error.code(), error.details()) from None
        # HealthCheckResponse{status = 1}: field 1, varint.
        status = response[1] if len(response) >= 2 and response[0] == 0x08 else 0
        return {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}.get(
            status, str(status))
