// The API reference page: Swagger UI on the server's document. "Try it out" calls this same
// server, with the dashboard's access token (localStorage, as app.js keeps it) when there is one.
const TOKEN_KEY = 'orbitlab.token';

window.ui = SwaggerUIBundle({
  url: new URL('../v1/openapi.json', window.location.href).href,
  dom_id: '#swagger-ui',
  deepLinking: true,
  docExpansion: 'list',
  defaultModelsExpandDepth: 0,
  // The server refuses what the document does not list; nothing is sent to a validator service.
  validatorUrl: null,
  requestInterceptor: (request) => {
    const token = localStorage.getItem(TOKEN_KEY);
    if (token && !request.headers.Authorization) request.headers.Authorization = `Bearer ${token}`;
    return request;
  },
});
