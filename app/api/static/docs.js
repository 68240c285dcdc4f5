// Starts Swagger UI on the schema the page names.  A file of its own, not an inline script,
// so that a Content-Security-Policy of script-src 'self' allows the page.
const root = document.getElementById("swagger-ui");
window.ui = SwaggerUIBundle({
  url: new URL(root.dataset.openapiUrl, document.baseURI).href,
  dom_id: "#swagger-ui",
  layout: "BaseLayout",
  deepLinking: true,
  displayOperationId: true, // the short ids a generated client names its functions by
  validatorUrl: null, // the default sends the schema to an outside validator
  presets: [SwaggerUIBundle.presets.apis, SwaggerUIBundle.SwaggerUIStandalonePreset],
});
